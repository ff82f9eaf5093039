/* srcpath.c: camera paths from transforms.json, COLMAP images.txt and MPEG pose traces
 * (srcpath.h). */
#include "capture/srcpath.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "capture/colmap.h"
#include "capture/transforms.h"
#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/lex.h"

/* transforms_probe_fn of a camera path: frames without w and h get the dataset's view 0's. */
static int srcpath_probe(void *ctx, const import_set *s, const import_view *v, int *w, int *h,
                         ldir_err *e)
{
    (void)s;
    (void)v;
    (void)e;
    const dataset *ds = ctx;
    *w = ds->views[0].cam.w;
    *h = ds->views[0].cam.h;
    return 0;
}

static int srcpath_ends(const char *s, const char *ext)
{
    const size_t n = strlen(s), m = strlen(ext);
    return n > m && strcasecmp(s + n - m, ext) == 0;
}

int srcpath_kind(const char *file)
{
    if (srcpath_ends(file, ".json")) return SRCPATH_TRANSFORMS;
    if (srcpath_ends(file, ".txt")) return SRCPATH_COLMAP;
    if (srcpath_ends(file, ".csv")) return SRCPATH_CSV;
    return SRCPATH_LDIR;
}

static void srcpath_dir(const char *file, char *dir, size_t n)
{
    const char *slash = strrchr(file, '/');
    if (!slash) snprintf(dir, n, ".");
    else snprintf(dir, n, "%.*s", (int)(slash == file ? 1 : slash - file), file);
}

/* OMAF pose (degrees) -> camera with ldir's axes: forward R x, left R y, up R z. */
static void srcpath_omaf_pose(const double *row, cam *c)
{
    const double y = DEG2RAD(row[3]), p = DEG2RAD(row[4]), r = DEG2RAD(row[5]);
    const m4 R = m4_mul(m4_rotate_z(y), m4_mul(m4_rotate_y(p), m4_rotate_x(r)));
    const v3 fwd = m4_mul_dir(R, v3_make(1, 0, 0)), left = m4_mul_dir(R, v3_make(0, 1, 0)),
             up = m4_mul_dir(R, v3_make(0, 0, 1));
    const v3 col[3] = {v3_scale(left, -1), v3_scale(up, -1), fwd}; /* x right, y down, z forward */
    m4 c2w = m4_identity();
    for (int a = 0; a < 3; a++) {
        c2w.m[0][a] = col[a].x;
        c2w.m[1][a] = col[a].y;
        c2w.m[2][a] = col[a].z;
    }
    c2w.m[0][3] = row[0];
    c2w.m[1][3] = row[1];
    c2w.m[2][3] = row[2];
    cam_set_pose(c, m4_rigid_inverse(c2w));
}

/* The rows of a pose trace: n cameras into *out (ldir_malloc'd). */
static int srcpath_csv(const char *file, const dataset *ds, cam **out, long *n, ldir_err *e)
{
    lex L;
    if (lex_open(&L, file, LEX_MAX_FILE, e)) return e->code;
    for (char *q = L.buf; *q; q++) /* commas separate like blanks */
        if (*q == ',') *q = ' ';
    size_t cap = 0;
    cam *cams = NULL;
    int rc = 0, first = 1;
    *n = 0;
    while (lex_next(&L)) {
        double row[6];
        if (first && L.ntok == 6 && lex_is(&L, 0, "X")) { /* the header row */
            first = 0;
            continue;
        }
        first = 0;
        if ((rc = lex_want(&L, 6, "pose (X,Y,Z,Yaw,Pitch,Roll)", e))) break;
        static const char *const what[6] = {"X", "Y", "Z", "Yaw", "Pitch", "Roll"};
        for (int k = 0; k < 6 && !rc; k++) rc = lex_num(&L, k, what[k], &row[k], e);
        if (rc) break;
        if (*n == PATH_MAX_FRAMES) {
            rc = lex_err(&L, e, LDIR_ERANGE, "more than %ld poses", PATH_MAX_FRAMES);
            break;
        }
        if (ldir_grow((void **)&cams, &cap, (size_t)*n + 1, sizeof *cams, 64)) {
            rc = lex_err(&L, e, LDIR_ENOMEM, "out of memory for %ld poses", *n + 1);
            break;
        }
        cam *c = &cams[(*n)++];
        *c = ds->views[0].cam;
        srcpath_omaf_pose(row, c);
    }
    lex_close(&L);
    if (!rc && !*n) rc = err_set(e, LDIR_EFORMAT, file, 0, "no poses");
    if (rc) {
        ldir_free(cams);
        *n = 0;
        return rc;
    }
    *out = cams;
    return 0;
}

int srcpath_load(const char *file, const dataset *ds, campath *p, ldir_err *e)
{
    memset(p, 0, sizeof *p);
    const int kind = srcpath_kind(file);
    cam *cams = NULL;
    long n = 0;
    int rc = 0;
    if (kind == SRCPATH_CSV) {
        if ((rc = srcpath_csv(file, ds, &cams, &n, e))) return rc;
    } else if (kind == SRCPATH_TRANSFORMS || kind == SRCPATH_COLMAP) {
        char dir[DATASET_PATH_MAX], other[DATASET_PATH_MAX];
        srcpath_dir(file, dir, sizeof dir);
        import_set s;
        lex L, C;
        if (lex_open(&L, file, LEX_MAX_FILE, e)) return e->code;
        if (kind == SRCPATH_TRANSFORMS) {
            rc = transforms_parse(L.buf, L.len, file, dir, srcpath_probe, (void *)ds,
                                  TRANSFORMS_CAMERAS, &s, e);
        } else if (!(rc = fs_join(other, sizeof other, dir, "cameras.txt", e)) &&
                   !(rc = lex_open(&C, other, LEX_MAX_FILE, e))) {
            rc = colmap_parse(C.buf, C.len, other, L.buf, L.len, file, dir, &s, e);
            lex_close(&C);
        }
        lex_close(&L);
        if (rc) return rc;
        n = s.n;
        cams = ldir_calloc((size_t)n, sizeof *cams);
        if (!cams) rc = err_set(e, LDIR_ENOMEM, file, 0, "out of memory for %ld cameras", n);
        for (long k = 0; k < n && !rc; k++) cams[k] = s.v[k].cam;
        import_set_free(&s);
        if (rc) return rc;
    } else {
        return err_set(e, LDIR_EUSAGE, file, 0, "not a transforms.json, images.txt or pose CSV");
    }
    if (ds->has_source) /* source world -> ldir's: w2c_ldir = w2c_src * source^-1 */
        for (long k = 0; k < n; k++)
            cam_set_pose(&cams[k], m4_mul(cams[k].w2c, m4_rigid_inverse(ds->source)));
    rc = path_from_cams(file, cams, n, p, e);
    ldir_free(cams);
    return rc;
}
