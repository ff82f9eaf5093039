/* dsint.c: the dataset's integrity checks beyond single fields (see dsint.h). */
#include "data/dsint.h"

#include <math.h>
#include <string.h>

#include "core/checksum.h"
#include "core/vmath.h"

uint32_t dsint_index_sum(const char *text, size_t len, size_t *at)
{
    size_t end = len;
    while (end > 0 && (text[end - 1] == '\n' || text[end - 1] == '\r' || text[end - 1] == ' ' ||
                       text[end - 1] == '\t'))
        end--;
    size_t start = end;
    while (start > 0 && text[start - 1] != '\n') start--;
    *at = start;
    return cksum_update(0, text, start);
}

int dsint_parse_index_sum(lex *L, int have, size_t at, uint32_t *want, ldir_err *e)
{
    if (!have)
        return err_set(e, LDIR_EFORMAT, L->path, 0,
                       "file ends before its 'checksum' line (the index is cut short)");
    if (!lex_is(L, 0, "checksum"))
        return lex_err(L, e, LDIR_ESYNTAX, "expected 'checksum HEX' after the view lines");
    if (lex_want(L, 2, "checksum", e)) return e->code;
    if (cksum_parse(L->tok[1], want))
        return lex_err(L, e, LDIR_ESYNTAX, "expected %d hex digits for the checksum, got '%s'",
                       CKSUM_HEX_LEN, L->tok[1]);
    if ((size_t)(L->tok[0] - L->buf) != at || lex_next(L))
        return lex_err(L, e, LDIR_EFORMAT, "the 'checksum' line must be the last line of the index");
    return 0;
}

int dsint_check_azimuth(const lex *L, const dataset_view *v, const dataset_circle *c, ldir_err *e)
{
    const v3 o = cam_center(&v->cam);
    if (hypot(o.x, o.z) <= 1e-9 * c->radius) return 0; /* on the axis: no azimuth to compare */
    double got = RAD2DEG(atan2(o.x, o.z));
    if (got < 0) got += 360.0;
    double d = fabs(got - v->azimuth);
    if (d > 180.0) d = 360.0 - d;
    const double half = 180.0 / c->dense;
    if (!(d < half))
        return lex_err(L, e, LDIR_ERANGE,
                       "azimuth %.17g disagrees with the matrix, whose camera is at azimuth %.6g "
                       "(%.3g degrees apart, half the circle's spacing is %.3g)",
                       v->azimuth, got, d, half);
    return 0;
}

/* "R = 2.9e+38 is not in [0, 1]" and the like into why[n], or 0 if the valid pixel k is physical. */
static int dsint_pixel_bad(const dataset_pixels *p, size_t k, char *why, size_t n)
{
    static const char *const rgb[3] = {"R", "G", "B"}, *const pos[3] = {"P.X", "P.Y", "P.Z"};
    const double z = p->depth[k];
    if (!(z > 0 && z <= 2 * DATASET_MAX_COORD)) {
        snprintf(why, n, "depth %g is not in (0, %g]", z, 2 * DATASET_MAX_COORD);
        return 1;
    }
    for (int c = 0; c < 3; c++) {
        const double col = p->rgb[3 * k + (size_t)c], q = p->pos[3 * k + (size_t)c];
        if (!(col >= -DATASET_COLOR_EPS && col <= 1 + DATASET_COLOR_EPS)) {
            snprintf(why, n, "%s = %g is not in [0, 1]", rgb[c], col);
            return 1;
        }
        if (!(fabs(q) <= DATASET_MAX_COORD)) {
            snprintf(why, n, "%s = %g is more than %g metres out", pos[c], q, DATASET_MAX_COORD);
            return 1;
        }
        if (p->nrm && !isfinite(p->nrm[3 * k + (size_t)c])) {
            snprintf(why, n, "a normal is not finite");
            return 1;
        }
    }
    return 0;
}

int dsint_check_pixels(const dataset_pixels *p, const char *path, ldir_err *e)
{
    for (int y = 0; y < p->h; y++)
        for (int x = 0; x < p->w; x++) {
            const size_t k = (size_t)y * (size_t)p->w + (size_t)x;
            char why[160];
            if (p->valid[k] && dsint_pixel_bad(p, k, why, sizeof why))
                return err_set(e, LDIR_ERANGE, path, 0, "pixel (%d, %d): %s: not written", x, y, why);
        }
    return 0;
}
