/* import.h: posed RGB-D views from other tools' files (transforms.json: transforms.h; COLMAP:
 * colmap.h) into an ldir dataset (docs/import.md).
 *
 * A format reader fills an import_set: per view its camera in the source's own world (converted
 * to ldir's camera axes, x right, y down, z forward) and where its colour and depth are. Then
 *     turntable t;
 *     if (import_write(&set, "out/ds", &o, &t, &e)) ...   // nothing is left at out/ds on failure
 *     turntable_free(&t);
 * finds the sampling circles (turntable.h), maps every view into ldir's frame, converts the pixels
 * (P = c2w_ldir * unproject(u, v, depth)), and writes the dataset with the source transform in
 * views.txt (dataset.h `source`).
 *
 * Pixels: colour from an EXR is linear; from any other file (PNG, JPEG) it is sRGB-encoded and
 * decoded to linear. Channels R, G, B (or Y, grey), optional A: A = 0 marks no surface. Depth is
 * planar, along the optical axis, in scene units: an EXR (import_depth_channel) or COLMAP's
 * binary depth map; 0, >= IMPORT_DEPTH_FAR, inf or NaN = no surface, a negative depth is an error.
 */
#ifndef LDIR_IMPORT_H
#define LDIR_IMPORT_H

#include "data/dataset.h"
#include "capture/turntable.h"
#include "core/camera.h"
#include "core/err.h"
#include "image/image.h"

#define IMPORT_DEPTH_FAR 1e9        /* depths at or above this are "no surface" (Blender: 1e10) */
#define IMPORT_RIGID_EPS 1e-4       /* a source rotation's orthonormality (float-precision files) */
#define IMPORT_NAME 96

enum { IMPORT_DEPTH_EXR, IMPORT_DEPTH_COLMAP };

typedef struct import_view {
    char name[IMPORT_NAME];        /* "frames[3]", "image 7 'a.png'": names the view in messages */
    char color_field[IMPORT_NAME]; /* the field that named the colour ("frames[3].file_path") */
    char depth_field[IMPORT_NAME];
    cam cam;                       /* intrinsics; pose in the source's world, ldir camera axes */
    char color[DATASET_PATH_MAX];  /* path as resolved; a missing extension is tried as .png, .exr */
    char depth[DATASET_PATH_MAX];
    int depth_kind;                /* IMPORT_DEPTH_* */
} import_view;

typedef struct import_set {
    char what[DATASET_PATH_MAX];   /* the source file, first word of every message */
    int n;
    import_view *v;                /* n views, the source's order */
} import_set;

int import_set_alloc(import_set *s, int n, ldir_err *e);
void import_set_free(import_set *s);

typedef struct import_opts {
    const char *scene_file;        /* copied to DATASET/scene.scene if set (validate it first) */
    int force;                     /* replace an existing DATASET */
    int sparse_every;              /* 0 = TURNTABLE_SPARSE_DEFAULT */
    double tolerance;              /* turntable_opts.tolerance (0 = 1) */
    int views_only;                /* turntable_opts.views_only; the dataset says views-only */
    img_write_opts exr;
} import_opts;

/* Fit, convert and write (see above). fit (may be NULL) receives the turntable; free it. */
int import_write(const import_set *s, const char *out_dataset, const import_opts *o,
                 turntable *fit, ldir_err *e);

/* 16 numbers, row-major, as a rigid 4x4: finite, last row 0 0 0 1, rotation orthonormal within
 * IMPORT_RIGID_EPS with det +1; *out is re-orthonormalised (so views.txt's 1e-6 holds). what and
 * field name the matrix in messages. */
int import_rigid(const double *m16, const char *what, const char *field, m4 *out, ldir_err *e);

/* The colour file's path: as given if it exists, else with .png, then .exr appended. */
int import_resolve_color(const import_set *s, const import_view *v, char *out, size_t n,
                         ldir_err *e);
/* Index of the depth channel of a depth EXR: the first of Z, depth, Depth, V, Y, R present, also
 * as the last part of a layered name ("ViewLayer.Depth.Z"); -1 if none. */
int import_depth_channel(const img *im);

#endif
