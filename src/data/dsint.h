/* dsint.h: the integrity checks of a dataset that go beyond parsing one field (dataset.c calls
 * them; docs/dataset-format.md, "Integrity"):
 *   - the index's own checksum: the CRC-32 of views.txt's bytes before its last line, which is
 *     `checksum HEX` (version 2);
 *   - a view line's azimuth against its matrix (the two say where the camera is);
 *   - a writer's pixels against the physical ranges a reader enforces, so that a view whose
 *     checksum holds is also a view that loads.
 */
#ifndef LDIR_CAPTURE_DSINT_H
#define LDIR_CAPTURE_DSINT_H

#include <stddef.h>
#include <stdint.h>

#include "data/dataset.h"
#include "core/err.h"
#include "core/lex.h"

/* CRC-32 of text[0, *at), where *at is the offset of the start of the text's last line that is
 * not blank (0 for a single line): what a version 2 index's `checksum` line covers. Call it on the
 * bytes as read, before lexing cuts them. */
uint32_t dsint_index_sum(const char *text, size_t len, size_t *at);
/* The `checksum HEX` line at L's current line (have = lex_next found one): it must be exactly
 * `checksum` and 8 hex digits, start at offset at (the last line) and be followed by nothing.
 * *want gets its value; errors name the line (or, if the file ends first, the file). */
int dsint_parse_index_sum(lex *L, int have, size_t at, uint32_t *want, ldir_err *e);
/* The view's stored azimuth and the azimuth of its matrix's camera centre about the y axis
 * (docs/conventions.md: azimuth 0 on +z, 90 on +x) name the same slot of its circle: they differ
 * by less than half the circle's spacing, 180 / DENSE degrees. A capture's stored camera is the
 * nominal one, so the two agree to rounding; an import's azimuth is its slot's, within
 * TURNTABLE_TOL_SPACING x TURNTABLE_MAX_TOLERANCE = 0.4 of the spacing (views-only datasets,
 * whose azimuths are measured, are not checked). LDIR_ERANGE at L's line. */
int dsint_check_azimuth(const lex *L, const dataset_view *v, const dataset_circle *c, ldir_err *e);
/* Every valid pixel of p inside the physical ranges of docs/dataset-format.md (finite; R, G, B in
 * [0, 1] up to DATASET_COLOR_EPS; depth in (0, 2 DATASET_MAX_COORD]; |P.*| <= DATASET_MAX_COORD;
 * normals finite), else LDIR_ERANGE "PATH: pixel (x, y): ...: not written". */
int dsint_check_pixels(const dataset_pixels *p, const char *path, ldir_err *e);

#endif
