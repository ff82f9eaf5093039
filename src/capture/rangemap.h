/* rangemap.h: the thesis's own scan format (4.3.1), in and out: colour as binary PPM (P6) and the
 * range map as a text file, one pair per view, plus a poses.txt (docs/dataset-format.md).
 *
 * Range-map text file: a three-line header, then four images of rows x columns numbers each,
 * row by row (row 0 at the top), whitespace separated (the writer puts one image row per line):
 *     ldir-rangemap 1
 *     rows R
 *     columns C
 *     flag image   (0 or 1; 1 = the X, Y, Z of that pixel are valid)
 *     X image      camera-space x (right), metres
 *     Y image      camera-space y (down), metres
 *     Z image      camera-space z = depth along the optical axis, metres; the writer puts
 *                  RANGEMAP_BACKGROUND_Z where flag = 0 (the thesis's "very high value")
 * Every value must be a plain finite decimal; readers check the header before allocating.
 *
 *     rangemap rm; if (rangemap_read("scan/0003.txt", &rm, &e)) ...; rangemap_free(&rm);
 *     ldir capture --export-rangemap DIR:  rangemap_export_view() per view, then the poses file
 *     ldir import DIR -o DATASET:          rangemap_import()
 * poses.txt has the grammar of views.txt (dataset.h) with first line "ldir-poses 1"; the FILE
 * token of a view line is the stem NNNN of DIR/NNNN.ppm and DIR/NNNN.txt.
 */
#ifndef LDIR_RANGEMAP_H
#define LDIR_RANGEMAP_H

#include <stdint.h>

#include "data/dataset.h"
#include "core/camera.h"
#include "core/err.h"

#define RANGEMAP_MAGIC "ldir-rangemap"
#define RANGEMAP_VERSION 1
#define RANGEMAP_POSES "poses.txt"
/* Depth written for pixels without a return (ignored by readers because the flag is 0). */
#define RANGEMAP_BACKGROUND_Z 1e10

typedef struct rangemap {
    int rows, cols;
    unsigned char *flag;   /* rows * cols, 0 or 1 */
    float *xyz;            /* 3 per pixel, camera space */
} rangemap;

int rangemap_alloc(rangemap *rm, int rows, int cols, ldir_err *e);
void rangemap_free(rangemap *rm);
int rangemap_read(const char *path, rangemap *rm, ldir_err *e);
/* Atomic; numbers as %.9g so floats read back bit-exact. */
int rangemap_write(const char *path, const rangemap *rm, ldir_err *e);

/* Binary PPM (P6, maxval 255). *rgb = w * h * 3 bytes, row 0 at the top, caller frees with
 * ldir_free. */
int rangemap_ppm_read(const char *path, int *w, int *h, unsigned char **rgb, ldir_err *e);
int rangemap_ppm_write(const char *path, int w, int h, const unsigned char *rgb, ldir_err *e);

/* View pixels (world P) -> range map in the camera c and 8-bit colour (round(255 * rgb)). */
int rangemap_from_view(const dataset_pixels *px, const cam *c, rangemap *rm, unsigned char **rgb8,
                       ldir_err *e);
/* Range map + colour -> view pixels: P = c2w * xyz, depth = z (must be > 0 where flag = 1).
 * what names the files in messages. */
int rangemap_to_view(const rangemap *rm, const unsigned char *rgb8, const cam *c, const char *what,
                     dataset_pixels *px, ldir_err *e);
/* DIR/NNNN.ppm and DIR/NNNN.txt for view id. */
int rangemap_export_view(const char *dir, int id, const dataset_pixels *px, const cam *c,
                         ldir_err *e);

typedef struct rangemap_import_opts {
    const char *scene_file; /* copied to DATASET/scene.scene if set (validate it first) */
    int force;              /* replace an existing DATASET */
    img_write_opts exr;
} rangemap_import_opts;

/* Build DATASET from DIR/poses.txt and its PPM + range-map pairs (nothing partial is left). */
int rangemap_import(const char *dir, const char *out_dataset, const rangemap_import_opts *o,
                    int *nviews, ldir_err *e);

#endif
