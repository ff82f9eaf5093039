/* srcpath.h: camera paths in other tools' formats, rendered in the source's own coordinates
 * (docs/import.md):
 *   NAME.json    a transforms.json (transforms.h): frame k's camera; file paths are not needed,
 *                frames without w and h get the dataset's view 0's resolution
 *   images.txt   a COLMAP text model (colmap.h; cameras.txt beside it): image line k
 *   NAME.csv     an MPEG pose trace: rows X,Y,Z,Yaw,Pitch,Roll (a header row is skipped) with
 *                OMAF axes (x forward, y left, z up, degrees, R = Rz(yaw) Ry(pitch) Rx(roll));
 *                the intrinsics are the dataset's view 0's
 * A dataset imported from the same source (dataset.h has_source) maps the cameras into ldir's
 * world with its recorded transform; any other dataset takes them as they are.
 *
 *     campath p;
 *     if (srcpath_is_foreign("cams.json")) srcpath_load("cams.json", &ds, &p, &e); else path_load(...);
 *     ... path_camera(&p, k, ...) ...; path_free(&p);
 */
#ifndef LDIR_SRCPATH_H
#define LDIR_SRCPATH_H

#include "data/dataset.h"
#include "core/err.h"
#include "scene/path.h"

enum { SRCPATH_LDIR, SRCPATH_TRANSFORMS, SRCPATH_COLMAP, SRCPATH_CSV };

/* By the name: .json, .txt, .csv (case-insensitive); SRCPATH_LDIR for anything else. */
int srcpath_kind(const char *file);
/* Load a foreign camera path into p (path_from_cams), mapped by ds's source transform. */
int srcpath_load(const char *file, const dataset *ds, campath *p, ldir_err *e);

#endif
