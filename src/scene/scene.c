/* scene.c: the `.scene` parser (docs/scene-format.md); everything is validated here, once. */
#include "scene/scene.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/camera.h"
#include "core/fsutil.h"
#include "core/lex.h"

/* Two capsule/cylinder end points closer than this are the same point: the axis is undefined. */
#define SCENE_EPS_AXIS 1e-9 /* metres, far below any modelled feature */
/* A light direction shorter than this has no direction. */
#define SCENE_EPS_LIGHT 1e-12
#define SCENE_DEFAULT_AMBIENT 0.25 /* enough fill that surfaces facing away from the light keep texture */
#define SCENE_DEFAULT_SEED 1UL
/* Walk annulus when the file has no `walk`: from the largest rig circle out by this factor. */
#define SCENE_DEFAULT_WALK_OUTER 1.5

/* Parser state: the lexer, the scene being filled and what has been seen once already. */
typedef struct scene_parser {
    lex L;
    scene *s;
    ldir_err *e;
    int cap_mat, cap_prim;
    char dir[SCENE_PATH_MAX]; /* folder of the scene file ("" = current folder) */
    int seen_name, seen_light, seen_ambient, seen_seed;
    int seen_fx[4];
} scene_parser;

/* Token i must be the keyword word. */
static int scene_kw(const lex *L, int i, const char *word, ldir_err *e)
{
    if (i >= L->ntok) return lex_err(L, e, LDIR_ESYNTAX, "%s: missing '%s'", L->tok[0], word);
    if (!lex_is(L, i, word))
        return lex_err(L, e, LDIR_ESYNTAX, "%s: expected '%s', got '%s'", L->tok[0], word, L->tok[i]);
    return 0;
}

static int scene_v3(const lex *L, int i, const char *what, v3 *out, ldir_err *e)
{
    char w[96];
    double c[3];
    for (int k = 0; k < 3; k++) {
        snprintf(w, sizeof w, "%s %c", what, "xyz"[k]);
        if (lex_num_in(L, i + k, w, -SCENE_MAX_LEN, SCENE_MAX_LEN, &c[k], e)) return e->code;
    }
    *out = v3_make(c[0], c[1], c[2]);
    return 0;
}

static int scene_positive(const lex *L, int i, const char *what, double *out, ldir_err *e)
{
    if (lex_num(L, i, what, out, e)) return e->code;
    if (!(*out > 0)) return lex_err(L, e, LDIR_ERANGE, "%s %g must be > 0", what, *out);
    return lex_num_in(L, i, what, SCENE_MIN_LEN, SCENE_MAX_LEN, out, e);
}

/* R G B, each in [0, 1]. */
static int scene_color(const lex *L, int i, const char *what, float out[3], ldir_err *e)
{
    char w[96];
    for (int k = 0; k < 3; k++) {
        double c;
        snprintf(w, sizeof w, "%s %c", what, "rgb"[k]);
        if (lex_num(L, i + k, w, &c, e)) return e->code;
        if (c < 0 || c > 1) return lex_err(L, e, LDIR_ERANGE, "%s %g is not in 0..1", w, c);
        out[k] = (float)c;
    }
    return 0;
}

/* A name token (material, scene) that fits SCENE_NAME_MAX. */
static int scene_name_tok(const lex *L, int i, const char *what, char *out, ldir_err *e)
{
    if (i >= L->ntok) return lex_err(L, e, LDIR_ESYNTAX, "missing %s", what);
    size_t n = strlen(L->tok[i]);
    if (n >= SCENE_NAME_MAX)
        return lex_err(L, e, LDIR_ERANGE, "%s '%.20s...' is longer than %d characters", what,
                       L->tok[i], SCENE_NAME_MAX - 1);
    memcpy(out, L->tok[i], n + 1);
    return 0;
}

/* FILE relative to the scene's folder (or absolute) into out; it must exist and not be a folder. */
static int scene_resolve(const scene_parser *P, int i, const char *what, char *out, ldir_err *e)
{
    const lex *L = &P->L;
    if (i >= L->ntok) return lex_err(L, e, LDIR_ESYNTAX, "missing %s file", what);
    const char *f = L->tok[i];
    int r;
    if (f[0] == '/' || !P->dir[0])
        r = snprintf(out, SCENE_PATH_MAX, "%s", f);
    else
        r = snprintf(out, SCENE_PATH_MAX, "%s/%s", P->dir, f);
    if (r < 0 || r >= SCENE_PATH_MAX)
        return lex_err(L, e, LDIR_ERANGE, "%s file path is longer than %d characters", what,
                       SCENE_PATH_MAX - 1);
    if (!fs_exists(out) || fs_is_dir(out))
        return lex_err(L, e, LDIR_EMISSING, "%s file '%s' does not exist", what, out);
    return 0;
}

static int scene_find_material(const scene *s, const char *name)
{
    for (int i = 0; i < s->nmaterials; i++)
        if (strcmp(s->materials[i].name, name) == 0) return i;
    return -1;
}

/* `material NAME` at token i: an index of a material defined above. */
static int scene_use_material(const scene_parser *P, int i, int *out, ldir_err *e)
{
    const lex *L = &P->L;
    if (scene_kw(L, i, "material", e)) return e->code;
    if (i + 1 >= L->ntok) return lex_err(L, e, LDIR_ESYNTAX, "%s: missing material name", L->tok[0]);
    *out = scene_find_material(P->s, L->tok[i + 1]);
    if (*out < 0)
        return lex_err(L, e, LDIR_EMISSING, "material '%s' is not defined above", L->tok[i + 1]);
    return 0;
}

/* Grow an array of n items of size sz to hold one more (ldir_grow: *cap doubles from 16). */
static int scene_grow(void **arr, int n, int *cap, size_t sz, const lex *L, ldir_err *e)
{
    size_t c = (size_t)*cap;
    int rc = c > INT_MAX / 2 ? LDIR_GROW_RANGE : ldir_grow(arr, &c, (size_t)n + 1, sz, 16);
    if (rc == LDIR_GROW_RANGE) return lex_err(L, e, LDIR_ERANGE, "too many items");
    if (rc) return lex_err(L, e, LDIR_ENOMEM, "out of memory");
    *cap = (int)c;
    return 0;
}

static int scene_dir_material(scene_parser *P, ldir_err *e)
{
    const lex *L = &P->L;
    scene *s = P->s;
    scene_material m;
    memset(&m, 0, sizeof m);
    if (scene_name_tok(L, 1, "material name", m.name, e)) return e->code;
    if (scene_find_material(s, m.name) >= 0)
        return lex_err(L, e, LDIR_ESYNTAX, "material '%s' is already defined", m.name);
    if (scene_kw(L, 2, "color", e) || scene_color(L, 3, "color", m.color, e)) return e->code;
    int n = 6;
    m.tex = TEX_NONE;
    if (L->ntok > 6) {
        if (scene_kw(L, 6, "texture", e)) return e->code;
        if (lex_is(L, 7, "checker") || lex_is(L, 7, "stripes")) {
            m.tex = lex_is(L, 7, "checker") ? TEX_CHECKER : TEX_STRIPES;
            if (scene_positive(L, 8, m.tex == TEX_CHECKER ? "checker size" : "stripe width",
                               &m.tex_size, e) ||
                scene_color(L, 9, "texture color", m.tex_color, e))
                return e->code;
            n = 12;
        } else if (lex_is(L, 7, "noise")) {
            m.tex = TEX_NOISE;
            if (scene_positive(L, 8, "noise scale", &m.tex_size, e)) return e->code;
            n = 9;
        } else if (lex_is(L, 7, "image")) {
            m.tex = TEX_IMAGE;
            if (scene_resolve(P, 8, "texture image", m.tex_file, e)) return e->code;
            n = 9;
        } else {
            return lex_err(L, e, LDIR_ESYNTAX,
                           "texture: expected checker, stripes, noise or image, got '%s'",
                           L->ntok > 7 ? L->tok[7] : "nothing");
        }
    }
    if (lex_want(L, n, "material", e)) return e->code;
    if (s->nmaterials >= SCENE_MAX_MATERIALS)
        return lex_err(L, e, LDIR_ERANGE, "more than %d materials", SCENE_MAX_MATERIALS);
    if (scene_grow((void **)&s->materials, s->nmaterials, &P->cap_mat, sizeof m, L, e)) return e->code;
    s->materials[s->nmaterials++] = m;
    return 0;
}

/* `mesh FILE [fit SIZE] [at X Y Z] [rotate RX RY RZ] [scale S] [material NAME]`, options in any
 * order, each at most once. */
static int scene_mesh_options(scene_parser *P, scene_prim *p, ldir_err *e)
{
    const lex *L = &P->L;
    int seen_fit = 0, seen_at = 0, seen_rot = 0, seen_scale = 0, seen_mat = 0;
    for (int i = 2; i < L->ntok;) {
        const char *k = L->tok[i];
        int *seen = strcmp(k, "fit") == 0        ? &seen_fit
                    : strcmp(k, "at") == 0       ? &seen_at
                    : strcmp(k, "rotate") == 0   ? &seen_rot
                    : strcmp(k, "scale") == 0    ? &seen_scale
                    : strcmp(k, "material") == 0 ? &seen_mat
                                                 : NULL;
        if (!seen)
            return lex_err(L, e, LDIR_ESYNTAX,
                           "mesh: unexpected '%s' (options: fit, at, rotate, scale, material)", k);
        if (*seen) return lex_err(L, e, LDIR_ESYNTAX, "mesh: '%s' is given twice", k);
        *seen = 1;
        if (seen == &seen_fit) {
            if (scene_positive(L, i + 1, "mesh fit", &p->fit, e)) return e->code;
            i += 2;
        } else if (seen == &seen_at) {
            if (scene_v3(L, i + 1, "mesh at", &p->at, e)) return e->code;
            p->has_at = 1;
            i += 4;
        } else if (seen == &seen_rot) {
            if (scene_v3(L, i + 1, "mesh rotate", &p->rotate_deg, e)) return e->code;
            i += 4;
        } else if (seen == &seen_scale) {
            if (scene_positive(L, i + 1, "mesh scale", &p->scale, e)) return e->code;
            i += 2;
        } else {
            if (scene_use_material(P, i, &p->material, e)) return e->code;
            i += 2;
        }
    }
    return 0;
}

/* One primitive directive (sphere, ellipsoid, capsule, cylinder, box, mesh). */
static int scene_dir_prim(scene_parser *P, int kind, ldir_err *e)
{
    const lex *L = &P->L;
    scene *s = P->s;
    scene_prim p;
    memset(&p, 0, sizeof p);
    p.kind = kind;
    p.line = L->line;
    p.material = -1;
    p.scale = 1;
    int n = 0;
    switch (kind) {
    case PRIM_SPHERE:
        if (scene_kw(L, 1, "center", e) || scene_v3(L, 2, "sphere center", &p.a, e) ||
            scene_kw(L, 5, "radius", e) || scene_positive(L, 6, "sphere radius", &p.radius, e) ||
            scene_use_material(P, 7, &p.material, e))
            return e->code;
        n = 9;
        break;
    case PRIM_ELLIPSOID: {
        if (scene_kw(L, 1, "center", e) || scene_v3(L, 2, "ellipsoid center", &p.a, e) ||
            scene_kw(L, 5, "radii", e))
            return e->code;
        double r[3];
        for (int k = 0; k < 3; k++)
            if (scene_positive(L, 6 + k, "ellipsoid radius", &r[k], e)) return e->code;
        p.radii = v3_make(r[0], r[1], r[2]);
        if (scene_use_material(P, 9, &p.material, e)) return e->code;
        n = 11;
        break;
    }
    case PRIM_CAPSULE:
    case PRIM_CYLINDER: {
        const char *w = kind == PRIM_CAPSULE ? "capsule" : "cylinder";
        char what[32];
        snprintf(what, sizeof what, "%s radius", w);
        if (scene_kw(L, 1, "from", e) || scene_v3(L, 2, "from", &p.a, e) || scene_kw(L, 5, "to", e) ||
            scene_v3(L, 6, "to", &p.b, e) || scene_kw(L, 9, "radius", e) ||
            scene_positive(L, 10, what, &p.radius, e) || scene_use_material(P, 11, &p.material, e))
            return e->code;
        if (v3_len(v3_sub(p.b, p.a)) < SCENE_EPS_AXIS)
            return lex_err(L, e, LDIR_EDEGENERATE, "%s: 'from' and 'to' are the same point", w);
        n = 13;
        break;
    }
    case PRIM_BOX:
        if (scene_kw(L, 1, "min", e) || scene_v3(L, 2, "box min", &p.a, e) ||
            scene_kw(L, 5, "max", e) || scene_v3(L, 6, "box max", &p.b, e) ||
            scene_use_material(P, 9, &p.material, e))
            return e->code;
        if (!(p.a.x < p.b.x && p.a.y < p.b.y && p.a.z < p.b.z))
            return lex_err(L, e, LDIR_ERANGE, "box: min must be < max on every axis");
        n = 11;
        break;
    case PRIM_MESH:
        if (scene_resolve(P, 1, "mesh", p.file, e) || scene_mesh_options(P, &p, e)) return e->code;
        n = L->ntok;
        break;
    default:
        LDIR_ASSERT(0);
    }
    if (lex_want(L, n, L->tok[0], e)) return e->code;
    if (s->nprims >= SCENE_MAX_PRIMS)
        return lex_err(L, e, LDIR_ERANGE, "more than %d primitives", SCENE_MAX_PRIMS);
    if (scene_grow((void **)&s->prims, s->nprims, &P->cap_prim, sizeof p, L, e)) return e->code;
    s->prims[s->nprims++] = p;
    return 0;
}

/* `rig circle radius R height H fov DEG res W H dense N sparse_every K` (thesis 4.3: one circle
 * of dense views; the sparse baseline is every K-th of them). */
static int scene_dir_rig(scene_parser *P, ldir_err *e)
{
    const lex *L = &P->L;
    scene *s = P->s;
    scene_rig r;
    long w, h, dense, sparse;
    if (scene_kw(L, 1, "circle", e) || scene_kw(L, 2, "radius", e) ||
        scene_positive(L, 3, "rig radius", &r.radius, e) || scene_kw(L, 4, "height", e) ||
        lex_num_in(L, 5, "rig height", -SCENE_MAX_LEN, SCENE_MAX_LEN, &r.height, e) ||
        scene_kw(L, 6, "fov", e) || lex_num(L, 7, "rig fov", &r.fov, e))
        return e->code;
    if (!(r.fov >= CAM_MIN_FOV_DEG && r.fov < 180))
        return lex_err(L, e, LDIR_ERANGE, "rig fov %g is not in [%g, 180) degrees", r.fov, CAM_MIN_FOV_DEG);
    if (scene_kw(L, 8, "res", e) || lex_int(L, 9, "rig width", 1, CAM_MAX_RES, &w, e) ||
        lex_int(L, 10, "rig height in pixels", 1, CAM_MAX_RES, &h, e) || scene_kw(L, 11, "dense", e) ||
        lex_int(L, 12, "dense views", 1, SCENE_MAX_DENSE, &dense, e) ||
        scene_kw(L, 13, "sparse_every", e) ||
        lex_int(L, 14, "sparse_every", 1, dense, &sparse, e) || lex_want(L, 15, "rig", e))
        return e->code;
    if (!CAM_PIXELS_OK(w, h))
        return lex_err(L, e, LDIR_ERANGE, "rig res %ldx%ld is more than %ld pixels (8192x8192)", w, h,
                       CAM_MAX_PIXELS);
    if (s->nrigs >= SCENE_MAX_RIGS)
        return lex_err(L, e, LDIR_ERANGE, "more than %d rigs", SCENE_MAX_RIGS);
    r.w = (int)w;
    r.h = (int)h;
    r.dense = (int)dense;
    r.sparse_every = (int)sparse;
    s->rigs[s->nrigs++] = r;
    return 0;
}

/* `walk inner R1 outer R2 [ymin Y0 ymax Y1]`: the walkthrough annulus (thesis 3.3.5). */
static int scene_dir_walk(scene_parser *P, ldir_err *e)
{
    const lex *L = &P->L;
    scene_walk *w = &P->s->walk;
    if (w->set) return lex_err(L, e, LDIR_ESYNTAX, "walk is given twice");
    if (scene_kw(L, 1, "inner", e) || scene_positive(L, 2, "walk inner", &w->inner, e) ||
        scene_kw(L, 3, "outer", e) || lex_num_in(L, 4, "walk outer", -SCENE_MAX_LEN, SCENE_MAX_LEN, &w->outer, e))
        return e->code;
    if (!(w->inner < w->outer))
        return lex_err(L, e, LDIR_ERANGE, "walk: inner %g must be < outer %g", w->inner, w->outer);
    if (L->ntok > 5) {
        if (scene_kw(L, 5, "ymin", e) || lex_num_in(L, 6, "walk ymin", -SCENE_MAX_LEN, SCENE_MAX_LEN, &w->ymin, e) ||
            scene_kw(L, 7, "ymax", e) || lex_num_in(L, 8, "walk ymax", -SCENE_MAX_LEN, SCENE_MAX_LEN, &w->ymax, e) ||
            lex_want(L, 9, "walk", e))
            return e->code;
        if (!(w->ymin < w->ymax))
            return lex_err(L, e, LDIR_ERANGE, "walk: ymin %g must be < ymax %g", w->ymin, w->ymax);
        w->has_y = 1;
    }
    w->set = 1;
    return 0;
}

/* `effect KIND VALUE`: opt-in scanner imperfections, each kind at most once. */
static int scene_dir_effect(scene_parser *P, ldir_err *e)
{
    static const char *const kinds[4] = {"depth_noise", "turntable_jitter", "lift_jitter",
                                         "grazing_dropout"};
    /* upper bounds: beyond these the effect destroys the data rather than perturbing it */
    static const double hi[4] = {1.0, 180.0, 1.0, 90.0};
    const lex *L = &P->L;
    scene_effects *fx = &P->s->fx;
    double *dst[4] = {&fx->depth_noise, &fx->turntable_jitter, &fx->lift_jitter,
                      &fx->grazing_dropout};
    int k = 0;
    while (k < 4 && !lex_is(L, 1, kinds[k])) k++;
    if (k == 4)
        return lex_err(L, e, LDIR_ESYNTAX,
                       "effect: expected depth_noise, turntable_jitter, lift_jitter or "
                       "grazing_dropout, got '%s'", L->ntok > 1 ? L->tok[1] : "nothing");
    double v;
    if (lex_num(L, 2, kinds[k], &v, e) || lex_want(L, 3, "effect", e)) return e->code;
    if (!(v >= 0 && v < hi[k]))
        return lex_err(L, e, LDIR_ERANGE, "effect %s %g is not in [0, %g)", kinds[k], v, hi[k]);
    if (P->seen_fx[k]) return lex_err(L, e, LDIR_ESYNTAX, "effect %s is given twice", kinds[k]);
    P->seen_fx[k] = 1;
    *dst[k] = v;
    return 0;
}

/* A directive that may appear once. */
static int scene_once(const lex *L, int *seen, ldir_err *e)
{
    if (*seen) return lex_err(L, e, LDIR_ESYNTAX, "%s is given twice", L->tok[0]);
    *seen = 1;
    return 0;
}

static int scene_directive(scene_parser *P, ldir_err *e)
{
    const lex *L = &P->L;
    scene *s = P->s;
    if (lex_overflow(L)) return lex_err(L, e, LDIR_ESYNTAX, "more than %d tokens on one line", LEX_MAX_TOKENS);
    if (lex_is(L, 0, "name")) {
        if (scene_once(L, &P->seen_name, e) || lex_want(L, 2, "name", e)) return e->code;
        return scene_name_tok(L, 1, "scene name", s->name, e);
    }
    if (lex_is(L, 0, "light")) {
        v3 d;
        if (scene_once(L, &P->seen_light, e) || scene_v3(L, 1, "light", &d, e) ||
            lex_want(L, 4, "light", e))
            return e->code;
        if (v3_len(d) < SCENE_EPS_LIGHT)
            return lex_err(L, e, LDIR_EDEGENERATE, "light direction is the zero vector");
        s->light = v3_norm(d);
        s->light_given = d;
        s->has_light = 1;
        return 0;
    }
    if (lex_is(L, 0, "ambient")) {
        if (scene_once(L, &P->seen_ambient, e) || lex_num(L, 1, "ambient", &s->ambient, e) ||
            lex_want(L, 2, "ambient", e))
            return e->code;
        if (s->ambient < 0 || s->ambient > 1)
            return lex_err(L, e, LDIR_ERANGE, "ambient %g is not in 0..1", s->ambient);
        return 0;
    }
    if (lex_is(L, 0, "seed")) {
        long v;
        if (scene_once(L, &P->seen_seed, e) || lex_int(L, 1, "seed", 0, 2147483647L, &v, e) ||
            lex_want(L, 2, "seed", e))
            return e->code;
        s->seed = (unsigned long)v;
        return 0;
    }
    if (lex_is(L, 0, "material")) return scene_dir_material(P, e);
    if (lex_is(L, 0, "sphere")) return scene_dir_prim(P, PRIM_SPHERE, e);
    if (lex_is(L, 0, "ellipsoid")) return scene_dir_prim(P, PRIM_ELLIPSOID, e);
    if (lex_is(L, 0, "capsule")) return scene_dir_prim(P, PRIM_CAPSULE, e);
    if (lex_is(L, 0, "cylinder")) return scene_dir_prim(P, PRIM_CYLINDER, e);
    if (lex_is(L, 0, "box")) return scene_dir_prim(P, PRIM_BOX, e);
    if (lex_is(L, 0, "mesh")) return scene_dir_prim(P, PRIM_MESH, e);
    if (lex_is(L, 0, "rig")) return scene_dir_rig(P, e);
    if (lex_is(L, 0, "walk")) return scene_dir_walk(P, e);
    if (lex_is(L, 0, "effect")) return scene_dir_effect(P, e);
    return lex_err(L, e, LDIR_ESYNTAX, "unknown directive '%s'", L->tok[0]);
}

/* The scene's name when the file has no `name`: its base name without the extension. */
static void scene_default_name(scene *s, const char *path)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    size_t n = strcspn(b, ".");
    if (n == 0) n = strlen(b);
    if (n >= SCENE_NAME_MAX) n = SCENE_NAME_MAX - 1;
    memcpy(s->name, b, n);
    s->name[n] = 0;
}

int scene_parse(const char *path, const char *text, size_t len, scene *s, ldir_err *e)
{
    ldir_err local = {0};
    if (!e) e = &local;
    memset(s, 0, sizeof *s);
    if (!path) path = "<scene>";
    size_t plen = strlen(path);
    if (plen >= SCENE_PATH_MAX)
        return err_set(e, LDIR_ERANGE, NULL, 0, "scene path is longer than %d characters",
                       SCENE_PATH_MAX - 1);

    scene_parser P;
    memset(&P, 0, sizeof P);
    P.s = s;
    P.e = e;
    memcpy(s->path, path, plen + 1);
    const char *slash = strrchr(path, '/');
    if (slash) {
        size_t dl = slash == path ? 1 : (size_t)(slash - path);
        memcpy(P.dir, path, dl);
        P.dir[dl] = 0;
    }
    s->ambient = SCENE_DEFAULT_AMBIENT;
    s->seed = SCENE_DEFAULT_SEED;
    scene_default_name(s, path);

    /* s->path outlives the lexer's messages: point the lexer at the scene's own copy. */
    int rc = lex_open_mem(&P.L, s->path, text, len, e);
    if (rc) return rc;
    while (lex_next(&P.L))
        if ((rc = scene_directive(&P, e))) goto cleanup;
    int last = P.L.line > 0 ? P.L.line : 1;
    if (s->nprims == 0) {
        rc = err_set(e, LDIR_EMISSING, s->path, last, "the scene has no primitive or mesh");
        goto cleanup;
    }
    if (s->nrigs == 0) {
        rc = err_set(e, LDIR_EMISSING, s->path, last, "the scene has no `rig`");
        goto cleanup;
    }
    if (!s->walk.set) {
        /* No walk given: an annulus just outside the largest sampling circle (3.3.5: the sampling
         * circle bounds the walkthrough from inside). */
        double r = 0;
        for (int i = 0; i < s->nrigs; i++)
            if (s->rigs[i].radius > r) r = s->rigs[i].radius;
        s->walk.inner = r;
        s->walk.outer = r * SCENE_DEFAULT_WALK_OUTER;
    }
cleanup:
    lex_close(&P.L);
    if (rc) scene_free(s);
    return rc;
}

int scene_load(const char *path, scene *s, ldir_err *e)
{
    lex L;
    memset(s, 0, sizeof *s);
    int rc = lex_open(&L, path, LEX_MAX_FILE, e);
    if (rc) return rc;
    rc = scene_parse(path, L.buf, L.len, s, e);
    lex_close(&L);
    return rc;
}

void scene_free(scene *s)
{
    if (!s) return;
    ldir_free(s->materials);
    ldir_free(s->prims);
    s->materials = NULL;
    s->prims = NULL;
    s->nmaterials = s->nprims = s->nrigs = 0;
}
