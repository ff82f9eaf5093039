/* scene.h: a scene in memory, as `scenes/NAME.scene` describes it (docs/scene-format.md).
 *
 *     scene s; ldir_err e = {0};
 *     if (scene_load("scenes/bear.scene", &s, &e)) { fprintf(stderr, "%s\n", e.msg); ... }
 *     ... s.prims[i], s.rigs[0] ...
 *     scene_free(&s);
 * The parser validates everything (counts, ranges, finiteness, that mesh and texture files exist);
 * nothing downstream parses again. Lengths in metres, angles in degrees as written in the file.
 * scene_parse lexes in-memory text; `path` names it in messages and its folder resolves relative
 * mesh/texture files. The scene owns copies of everything (materials, prims arrays); a failed load
 * leaves nothing allocated (s->prims == s->materials == NULL), and scene_free may be called twice.
 * Defaults: name = file base name up to the first '.', ambient 0.25, seed 1, mesh scale 1, no fit,
 * no effects; without `walk`, walk.set = 0 and inner/outer = largest rig radius and 1.5 times it.
 */
#ifndef LDIR_SCENE_H
#define LDIR_SCENE_H

#include "core/err.h"
#include "core/vmath.h"

#define SCENE_NAME_MAX 64
#define SCENE_PATH_MAX 1024
#define SCENE_MAX_PRIMS 4096
#define SCENE_MAX_MATERIALS 256
#define SCENE_MAX_RIGS 8
#define SCENE_MAX_DENSE 4096 /* views per circle */
/* Physical ranges of scene and path numbers (docs/scene-format.md): a coordinate, a distance
 * or a size lies within SCENE_MAX_LEN metres, a size (radius, fit, checker cell) is at least
 * SCENE_MIN_LEN. The capture's shaders work in float: beyond them nothing renders (a radius of
 * 1e308 gave all-zero views). Scale factors and angles in degrees share the same bounds. */
#define SCENE_MAX_LEN 1e4
#define SCENE_MIN_LEN 1e-6

typedef enum { TEX_NONE, TEX_CHECKER, TEX_STRIPES, TEX_NOISE, TEX_IMAGE } scene_tex_kind;

typedef struct scene_material {
    char name[SCENE_NAME_MAX];
    float color[3];          /* albedo, 0..1 */
    int tex;                 /* scene_tex_kind */
    double tex_size;         /* checker cell / stripe width / noise scale, metres */
    float tex_color[3];      /* checker and stripes: the second colour */
    char tex_file[SCENE_PATH_MAX]; /* TEX_IMAGE: resolved path */
} scene_material;

typedef enum { PRIM_SPHERE, PRIM_ELLIPSOID, PRIM_CAPSULE, PRIM_CYLINDER, PRIM_BOX, PRIM_MESH } scene_prim_kind;

typedef struct scene_prim {
    int kind;            /* scene_prim_kind */
    int material;        /* index into materials; -1 for a mesh that keeps its own materials */
    int line;            /* line in the scene file, for messages */
    v3 a, b;             /* sphere/ellipsoid: a = centre; capsule/cylinder: from a to b; box: min a, max b */
    double radius;       /* sphere, capsule, cylinder */
    v3 radii;            /* ellipsoid */
    /* PRIM_MESH */
    char file[SCENE_PATH_MAX]; /* resolved path (relative to the scene file's folder) */
    double fit;          /* 0 = no fit; else largest bounding-box extent becomes fit */
    int has_at;
    v3 at;               /* bounding box bottom centre goes here (default origin) */
    v3 rotate_deg;       /* Euler degrees about x, then y, then z, applied before `at` */
    double scale;        /* 1 by default */
} scene_prim;

typedef struct scene_rig {
    double radius, height, fov; /* circle radius, camera height, horizontal fov (deg) */
    int w, h;
    int dense;           /* views at azimuths i * 360 / dense */
    int sparse_every;    /* the sparse set: every K-th dense view */
} scene_rig;

typedef struct scene_walk {
    int set;
    double inner, outer;
    int has_y;
    double ymin, ymax;
} scene_walk;

typedef struct scene_effects {
    double depth_noise;      /* sigma, metres, along the ray; 0 = off */
    double turntable_jitter; /* +-deg uniform per view; 0 = off */
    double lift_jitter;      /* +-m uniform per view; 0 = off */
    double grazing_dropout;  /* deg: flag 0 where the view is more oblique than this; 0 = off */
} scene_effects;

typedef struct scene {
    char name[SCENE_NAME_MAX];
    char path[SCENE_PATH_MAX]; /* the file it came from */
    int has_light;
    v3 light;                  /* unit direction toward the light, world space */
    v3 light_given;            /* the direction as the file gives it (scene_format writes it) */
    double ambient;            /* 0..1 */
    unsigned long seed;
    int nmaterials;
    scene_material *materials;
    int nprims;
    scene_prim *prims;
    int nrigs;
    scene_rig rigs[SCENE_MAX_RIGS];
    scene_walk walk;
    scene_effects fx;
} scene;

int scene_load(const char *path, scene *s, ldir_err *e);
int scene_parse(const char *path, const char *text, size_t len, scene *s, ldir_err *e);
void scene_free(scene *s);

/* The scene as `.scene` text that scene_parse reads back to the same scene (scene_write.c): every
 * directive written explicitly (name, ambient, seed, rotate and scale of a mesh), numbers to the
 * last bit (the light as given, light_given, so that it normalises to the same light). File names are
 * written as stored: resolved against the folder of the file the scene came from, so a scene
 * loaded from an absolute path reads back from any folder. LDIR_ERANGE for a name or file that
 * cannot be one token (a blank or '#' in the folder), LDIR_ENOMEM. *text: free() it. */
int scene_format(const scene *s, char **text, size_t *len, ldir_err *e);
/* scene_format into the file path (atomically, its folder created). */
int scene_write(const scene *s, const char *path, ldir_err *e);

#endif
