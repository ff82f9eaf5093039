/* path.c: the `.path` parser (docs/path-format.md); segments are expanded to frames at load. */
#include "scene/path.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/lex.h"
#include "scene/scene.h"

#define PATH_MAX_KEYS 100000 /* spline keys per spline: far more than any hand-written path */

typedef struct path_key {
    v3 eye, look;
    double fov;
} path_key;

typedef struct path_parser {
    lex L;
    campath *p;
    long cap;              /* frames allocated */
    int seen_res, seen_fov;
    /* the open spline (keys are collected until the next non-key line) */
    int spline_line;       /* 0 = no spline open */
    long spline_frames;
    int nkeys, cap_keys;
    path_key *keys;
} path_parser;

static int path_nul_line(const char *text, size_t len)
{
    const char *nul = memchr(text, '\0', len);
    if (!nul) return 0;
    int line = 1;
    for (const char *q = text; q < nul; q++) line += (*q == '\n');
    return line;
}

static int path_kw(const lex *L, int i, const char *word, ldir_err *e)
{
    if (i >= L->ntok) return lex_err(L, e, LDIR_ESYNTAX, "%s: missing '%s'", L->tok[0], word);
    if (!lex_is(L, i, word))
        return lex_err(L, e, LDIR_ESYNTAX, "%s: expected '%s', got '%s'", L->tok[0], word, L->tok[i]);
    return 0;
}

static int path_v3(const lex *L, int i, const char *what, v3 *out, ldir_err *e)
{
    char w[64];
    double c[3];
    for (int k = 0; k < 3; k++) {
        snprintf(w, sizeof w, "%s %c", what, "xyz"[k]);
        if (lex_num_in(L, i + k, w, -SCENE_MAX_LEN, SCENE_MAX_LEN, &c[k], e)) return e->code;
    }
    *out = v3_make(c[0], c[1], c[2]);
    return 0;
}

static int path_fov(const lex *L, int i, const char *what, double *out, ldir_err *e)
{
    if (lex_num(L, i, what, out, e)) return e->code;
    if (!(*out >= CAM_MIN_FOV_DEG && *out < 180))
        return lex_err(L, e, LDIR_ERANGE, "%s %g is not in [%g, 180) degrees", what, *out, CAM_MIN_FOV_DEG);
    return 0;
}

/* Make room for n more frames (the segment's count is known before expansion). */
static int path_reserve(path_parser *P, long n, int line, ldir_err *e)
{
    campath *p = P->p;
    if (n > PATH_MAX_FRAMES - p->nframes)
        return err_set(e, LDIR_ERANGE, p->path, line, "the path has more than %ld frames",
                       PATH_MAX_FRAMES);
    size_t need = (size_t)(p->nframes + n), cap = (size_t)P->cap;
    int rc = ldir_grow((void **)&p->frames, &cap, need, sizeof(path_frame), 64);
    if (rc == LDIR_GROW_RANGE) return err_set(e, LDIR_ERANGE, p->path, line, "too many frames");
    if (rc) return err_set(e, LDIR_ENOMEM, p->path, line, "out of memory for %zu frames", need);
    P->cap = (long)cap;
    return 0;
}

/* Append one frame (room reserved) after checking that its camera exists. */
static int path_add(path_parser *P, v3 eye, v3 look, double fov, int line, ldir_err *e)
{
    campath *p = P->p;
    LDIR_ASSERT(p->nframes < P->cap);
    cam c;
    ldir_err ce = {0};
    if (cam_look_at(&c, eye, look, fov, p->w, p->h, &ce))
        return err_set(e, ce.code, p->path, line, "frame %ld: %s", p->nframes, ce.msg);
    path_frame *f = &p->frames[p->nframes++];
    f->eye = eye;
    f->look = look;
    f->fov = fov;
    f->segment = p->nsegments;
    f->line = line;
    return 0;
}

/* Parse `look X Y Z` and `fov ...` options from token i on; each at most once.
 * allow_zoom permits `fov F0 to F1` (line segments). */
static int path_options(const lex *L, int i, v3 *look, int *has_look, double *f0, double *f1,
                        int allow_zoom, ldir_err *e)
{
    int seen_fov = 0;
    while (i < L->ntok) {
        if (lex_is(L, i, "look")) {
            if (*has_look) return lex_err(L, e, LDIR_ESYNTAX, "%s: 'look' is given twice", L->tok[0]);
            if (path_v3(L, i + 1, "look", look, e)) return e->code;
            *has_look = 1;
            i += 4;
        } else if (lex_is(L, i, "fov")) {
            if (seen_fov) return lex_err(L, e, LDIR_ESYNTAX, "%s: 'fov' is given twice", L->tok[0]);
            seen_fov = 1;
            if (path_fov(L, i + 1, "fov", f0, e)) return e->code;
            *f1 = *f0;
            i += 2;
            if (allow_zoom && lex_is(L, i, "to")) {
                if (path_fov(L, i + 1, "fov to", f1, e)) return e->code;
                i += 2;
            }
        } else {
            return lex_err(L, e, LDIR_ESYNTAX, "%s: unexpected '%s' (options: look, fov)",
                           L->tok[0], L->tok[i]);
        }
    }
    return 0;
}

static int path_need_header(const path_parser *P, ldir_err *e)
{
    if (!P->seen_res || !P->seen_fov)
        return lex_err(&P->L, e, LDIR_EMISSING, "`res` and `fov` must come before the first segment");
    return 0;
}

/* `orbit radius R height H from A0 step D frames N [look X Y Z] [fov F]`: frame j at azimuth
 * A0 + j D on the circle, with the project's azimuth convention (camera.h). */
static int path_dir_orbit(path_parser *P, ldir_err *e)
{
    const lex *L = &P->L;
    double r, h, a0, step, fov = P->p->fov, fov1;
    long n;
    v3 look = v3_make(0, 0, 0);
    int has_look = 0;
    if (path_need_header(P, e) || path_kw(L, 1, "radius", e) || lex_num(L, 2, "orbit radius", &r, e))
        return e->code;
    if (!(r > 0)) return lex_err(L, e, LDIR_ERANGE, "orbit radius %g must be > 0", r);
    if (r > SCENE_MAX_LEN)
        return lex_err(L, e, LDIR_ERANGE, "orbit radius %g is more than %g metres", r, SCENE_MAX_LEN);
    if (path_kw(L, 3, "height", e) || lex_num_in(L, 4, "orbit height", -SCENE_MAX_LEN, SCENE_MAX_LEN, &h, e) ||
        path_kw(L, 5, "from", e) || lex_num(L, 6, "orbit from", &a0, e) ||
        path_kw(L, 7, "step", e) || lex_num(L, 8, "orbit step", &step, e) ||
        path_kw(L, 9, "frames", e) || lex_int(L, 10, "frames", 1, PATH_MAX_FRAMES, &n, e) ||
        path_options(L, 11, &look, &has_look, &fov, &fov1, 0, e) ||
        path_reserve(P, n, L->line, e))
        return e->code;
    if (!has_look) look = v3_make(0, h, 0);
    for (long j = 0; j < n; j++) {
        double a = DEG2RAD(a0 + (double)j * step);
        if (path_add(P, v3_make(r * sin(a), h, r * cos(a)), look, fov, L->line, e)) return e->code;
    }
    P->p->nsegments++;
    return 0;
}

/* `line from X Y Z to X Y Z frames N [look X Y Z] [fov F0 [to F1]]`: frame j at t = j / (N - 1). */
static int path_dir_line(path_parser *P, ldir_err *e)
{
    const lex *L = &P->L;
    v3 a, b, look = v3_make(0, 0, 0);
    int has_look = 0;
    double f0 = P->p->fov, f1 = P->p->fov;
    long n;
    if (path_need_header(P, e) || path_kw(L, 1, "from", e) || path_v3(L, 2, "from", &a, e) ||
        path_kw(L, 5, "to", e) || path_v3(L, 6, "to", &b, e) || path_kw(L, 9, "frames", e) ||
        lex_int(L, 10, "frames", 1, PATH_MAX_FRAMES, &n, e) ||
        path_options(L, 11, &look, &has_look, &f0, &f1, 1, e) || path_reserve(P, n, L->line, e))
        return e->code;
    for (long j = 0; j < n; j++) {
        double t = n > 1 ? (double)j / (double)(n - 1) : 0.0;
        v3 eye = v3_add(a, v3_scale(v3_sub(b, a), t));
        /* default: the axis point at the camera's own height, so the view stays level */
        v3 at = has_look ? look : v3_make(0, eye.y, 0);
        if (path_add(P, eye, at, f0 + t * (f1 - f0), L->line, e)) return e->code;
    }
    P->p->nsegments++;
    return 0;
}

/* Uniform Catmull-Rom between p1 and p2 (u in [0, 1]); passes through p1 at u = 0 and p2 at 1. */
static double path_cr(double p0, double p1, double p2, double p3, double u)
{
    return 0.5 * (2 * p1 + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u * u +
                  (-p0 + 3 * p1 - 3 * p2 + p3) * u * u * u);
}

static v3 path_cr3(v3 p0, v3 p1, v3 p2, v3 p3, double u)
{
    return v3_make(path_cr(p0.x, p1.x, p2.x, p3.x, u), path_cr(p0.y, p1.y, p2.y, p3.y, u),
                   path_cr(p0.z, p1.z, p2.z, p3.z, u));
}

/* Expand the open spline: N frames evenly spaced in the spline parameter s in [0, nkeys - 1]
 * (key i at s = i); the end keys are duplicated as their own outer neighbours. */
static int path_close_spline(path_parser *P, ldir_err *e)
{
    if (!P->spline_line) return 0;
    int line = P->spline_line;
    P->spline_line = 0;
    int m = P->nkeys;
    if (m < 2)
        return err_set(e, LDIR_ESYNTAX, P->p->path, line,
                       "spline needs at least 2 `key` lines after it, found %d", m);
    long n = P->spline_frames;
    if (path_reserve(P, n, line, e)) return e->code;
    const path_key *K = P->keys;
    for (long j = 0; j < n; j++) {
        double s = n > 1 ? (double)j * (double)(m - 1) / (double)(n - 1) : 0.0;
        int i = (int)floor(s);
        if (i > m - 2) i = m - 2;
        double u = s - i;
        const path_key *k0 = &K[i > 0 ? i - 1 : 0], *k1 = &K[i], *k2 = &K[i + 1];
        const path_key *k3 = &K[i + 2 < m ? i + 2 : m - 1];
        v3 eye = path_cr3(k0->eye, k1->eye, k2->eye, k3->eye, u);
        v3 look = path_cr3(k0->look, k1->look, k2->look, k3->look, u);
        double fov = path_cr(k0->fov, k1->fov, k2->fov, k3->fov, u);
        if (path_add(P, eye, look, fov, line, e)) return e->code;
    }
    P->p->nsegments++;
    P->nkeys = 0;
    return 0;
}

/* `spline frames N`, then `key X Y Z [look X Y Z] [fov F]` lines. */
static int path_dir_spline(path_parser *P, ldir_err *e)
{
    const lex *L = &P->L;
    long n;
    if (path_need_header(P, e) || path_kw(L, 1, "frames", e) ||
        lex_int(L, 2, "frames", 1, PATH_MAX_FRAMES, &n, e) || lex_want(L, 3, "spline", e))
        return e->code;
    P->spline_line = L->line;
    P->spline_frames = n;
    P->nkeys = 0;
    return 0;
}

static int path_dir_key(path_parser *P, ldir_err *e)
{
    const lex *L = &P->L;
    if (!P->spline_line) return lex_err(L, e, LDIR_ESYNTAX, "`key` outside a spline");
    path_key k;
    double f1;
    int has_look = 0;
    k.fov = P->p->fov;
    if (path_v3(L, 1, "key", &k.eye, e) ||
        path_options(L, 4, &k.look, &has_look, &k.fov, &f1, 0, e))
        return e->code;
    /* default look: the axis at the key's height; interpolating these gives (0, y, 0) exactly */
    if (!has_look) k.look = v3_make(0, k.eye.y, 0);
    if (P->nkeys >= PATH_MAX_KEYS)
        return lex_err(L, e, LDIR_ERANGE, "more than %d keys in one spline", PATH_MAX_KEYS);
    size_t cap = (size_t)P->cap_keys; /* <= 2 * PATH_MAX_KEYS */
    if (ldir_grow((void **)&P->keys, &cap, (size_t)P->nkeys + 1, sizeof *P->keys, 16))
        return lex_err(L, e, LDIR_ENOMEM, "out of memory");
    P->cap_keys = (int)cap;
    P->keys[P->nkeys++] = k;
    return 0;
}

static int path_directive(path_parser *P, ldir_err *e)
{
    const lex *L = &P->L;
    campath *p = P->p;
    if (lex_overflow(L)) return lex_err(L, e, LDIR_ESYNTAX, "more than %d tokens on one line", LEX_MAX_TOKENS);
    if (lex_is(L, 0, "key")) return path_dir_key(P, e);
    if (path_close_spline(P, e)) return e->code;
    if (lex_is(L, 0, "res") || lex_is(L, 0, "fov")) {
        int is_res = lex_is(L, 0, "res");
        if (p->nsegments > 0)
            return lex_err(L, e, LDIR_ESYNTAX, "`%s` must come before the first segment", L->tok[0]);
        int *seen = is_res ? &P->seen_res : &P->seen_fov;
        if (*seen) return lex_err(L, e, LDIR_ESYNTAX, "`%s` is given twice", L->tok[0]);
        *seen = 1;
        if (is_res) {
            long w, h;
            if (lex_int(L, 1, "width", 1, CAM_MAX_RES, &w, e) ||
                lex_int(L, 2, "height", 1, CAM_MAX_RES, &h, e) || lex_want(L, 3, "res", e))
                return e->code;
            if (!CAM_PIXELS_OK(w, h))
                return lex_err(L, e, LDIR_ERANGE, "res %ldx%ld is more than %ld pixels (8192x8192)", w,
                               h, CAM_MAX_PIXELS);
            p->w = (int)w;
            p->h = (int)h;
            p->res_line = L->line;
            return 0;
        }
        return path_fov(L, 1, "fov", &p->fov, e) || lex_want(L, 2, "fov", e) ? e->code : 0;
    }
    if (lex_is(L, 0, "orbit")) return path_dir_orbit(P, e);
    if (lex_is(L, 0, "line")) return path_dir_line(P, e);
    if (lex_is(L, 0, "spline")) return path_dir_spline(P, e);
    return lex_err(L, e, LDIR_ESYNTAX, "unknown directive '%s'", L->tok[0]);
}

int path_from_cams(const char *name, const cam *cams, long n, campath *p, ldir_err *e)
{
    memset(p, 0, sizeof *p);
    snprintf(p->path, sizeof p->path, "%s", name);
    if (n < 1 || n > PATH_MAX_FRAMES)
        return err_set(e, LDIR_ERANGE, name, 0, "%ld cameras is not in 1..%ld", n, PATH_MAX_FRAMES);
    p->cams = ldir_calloc((size_t)n, sizeof *p->cams);
    if (!p->cams) return err_set(e, LDIR_ENOMEM, name, 0, "out of memory for %ld cameras", n);
    memcpy(p->cams, cams, (size_t)n * sizeof *cams);
    p->nframes = n;
    p->nsegments = 1;
    p->w = cams[0].w;
    p->h = cams[0].h;
    p->fov = cam_fov_h_deg(&cams[0]);
    return 0;
}

void path_free(campath *p)
{
    if (!p) return;
    ldir_free(p->frames);
    ldir_free(p->cams);
    p->cams = NULL;
    p->frames = NULL;
    p->nframes = 0;
    p->nsegments = 0;
}

int path_parse(const char *file, const char *text, size_t len, campath *p, ldir_err *e)
{
    ldir_err local = {0};
    if (!e) e = &local;
    memset(p, 0, sizeof *p);
    if (!file) file = "<path>";
    size_t fl = strlen(file);
    if (fl >= sizeof p->path)
        return err_set(e, LDIR_ERANGE, NULL, 0, "path file name is longer than %zu characters",
                       sizeof p->path - 1);
    memcpy(p->path, file, fl + 1);
    int nul = path_nul_line(text, len);
    if (nul) return err_set(e, LDIR_EFORMAT, p->path, nul, "not a text file (NUL byte)");

    path_parser P;
    memset(&P, 0, sizeof P);
    P.p = p;
    int rc = lex_open_mem(&P.L, p->path, text, len, e);
    if (rc) return rc;
    while (lex_next(&P.L))
        if ((rc = path_directive(&P, e))) goto cleanup;
    if ((rc = path_close_spline(&P, e))) goto cleanup;
    if (p->nframes == 0) {
        rc = err_set(e, LDIR_EMISSING, p->path, P.L.line > 0 ? P.L.line : 1,
                     "the path has no frames (no orbit, line or spline)");
        goto cleanup;
    }
cleanup:
    ldir_free(P.keys);
    lex_close(&P.L);
    if (rc) path_free(p);
    return rc;
}

int path_load(const char *file, campath *p, ldir_err *e)
{
    lex L;
    memset(p, 0, sizeof *p);
    int rc = lex_open(&L, file, LEX_MAX_FILE, e);
    if (rc) return rc;
    rc = path_parse(file, L.buf, L.len, p, e);
    lex_close(&L);
    return rc;
}

int path_camera(const campath *p, long k, int w, int h, cam *c, ldir_err *e)
{
    if (k < 0 || k >= p->nframes)
        return err_set(e, LDIR_ERANGE, p->path, 0, "frame %ld is not in 0..%ld", k, p->nframes - 1);
    if (w < 0 || h < 0)
        return err_set(e, LDIR_ERANGE, p->path, 0, "resolution %dx%d is negative", w, h);
    const int own = w == 0 && h == 0 && p->cams; /* a given camera keeps its resolution */
    if (w > 0 && h == 0) {
        double hh = floor((double)w * p->h / p->w + 0.5);
        h = hh < 1 ? 1 : hh > CAM_MAX_RES ? CAM_MAX_RES + 1 : (int)hh;
    } else if (h > 0 && w == 0) {
        double ww = floor((double)h * p->w / p->h + 0.5);
        w = ww < 1 ? 1 : ww > CAM_MAX_RES ? CAM_MAX_RES + 1 : (int)ww;
    } else if (w == 0 && h == 0) {
        w = p->w;
        h = p->h;
    }
    if (p->cams) { /* a given camera, its intrinsics scaled to w x h */
        const cam *g = &p->cams[k];
        if (own) {
            *c = *g;
            return 0;
        }
        if (w > CAM_MAX_RES || h > CAM_MAX_RES)
            return err_set(e, LDIR_ERANGE, p->path, 0, "resolution %dx%d is above %d", w, h, CAM_MAX_RES);
        const double sx = (double)w / g->w, sy = (double)h / g->h;
        *c = *g;
        c->w = w;
        c->h = h;
        c->fx *= sx;
        c->cx *= sx;
        c->fy *= sy;
        c->cy *= sy;
        return 0;
    }
    const path_frame *f = &p->frames[k];
    ldir_err ce = {0};
    if (cam_look_at(c, f->eye, f->look, f->fov, w, h, &ce))
        return err_set(e, ce.code, p->path, 0, "frame %ld: %s", k, ce.msg);
    return 0;
}
