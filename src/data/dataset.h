/* dataset.h: a captured dataset on disk (docs/dataset-format.md) and in memory.
 *
 * On disk, DATASET/ holds
 *     views.txt        the index: versioned header, circles, one line per view (camera, set, file)
 *     scene.scene      byte copy of the scene that was scanned (absent for imports without --scene)
 *     dense/NNNN.exr   one EXR per view, NNNN = zero-padded view id in capture order; channels
 *                      R G B A Z P.X P.Y P.Z [N.X N.Y N.Z] (docs/conventions.md)
 * The sparse set is an index into the dense views (the `sparse` flag of a view line).
 *
 * Reading (prep, render):
 *     dataset ds; ldir_err e = {0};
 *     if (dataset_open("out/ds", &ds, &e)) ...       // validates views.txt and that files exist
 *     for (int i = 0; i < ds.nviews; i++) {
 *         dataset_pixels px;                         // memory layout, not the file's
 *         if (dataset_load_view(&ds, i, &px, &e)) ... // validates the EXR against views.txt
 *         ... px.rgb[3 * (j * px.w + i)], px.valid[j * px.w + i], px.pos, px.depth ...
 *         dataset_pixels_free(&px);
 *     }
 *     dataset_close(&ds);
 * Writing (capture, import): dataset_begin makes a temporary sibling folder, the writer fills it
 * (dataset_write_view, then dataset_write_index last), dataset_commit renames it into place;
 * dataset_abort removes it after a failure, so no partial dataset is ever left at DATASET.
 * Ownership: dataset_open allocates ds.views (freed by dataset_close); dataset_load_view
 * allocates the arrays of *out (freed by dataset_pixels_free), also on failure nothing leaks.
 */
#ifndef LDIR_DATASET_H
#define LDIR_DATASET_H

#include <stdint.h>

#include "core/camera.h"
#include "core/err.h"
#include "data/layout.h"
#include "image/image.h"
#include "scene/scene.h"

#define DATASET_MAGIC "ldir-views" /* first line: "ldir-views 2" */
#define DATASET_POSES_MAGIC "ldir-poses" /* poses.txt of a range-map folder, same grammar */
/* Version 2: every view line ends with its file's CRC-32 and the index ends with the CRC-32 of
 * its own bytes (line `checksum HEX`). Version 1 (no checksums: datasets of an older ldir) is
 * still read; poses.txt is written as version 1 (its FILE is a stem, not one file). */
#define DATASET_VERSION 2
#define DATASET_VERSION_MIN 1
#define DATASET_POSES_VERSION 1
#define DATASET_MAX_VIEWS ((long)SCENE_MAX_RIGS * SCENE_MAX_DENSE)
#define DATASET_PATH_MAX 1024
/* Orthonormality tolerance of a stored rotation: %.17g text round-trips exactly, so only the
 * rounding of whoever made the matrix matters (a real scanner's poses: about 1e-9). */
#define DATASET_RIGID_EPS 1e-6
/* Physical ranges of a view's valid pixels: colour in [0, 1] (up to DATASET_COLOR_EPS over, for
 * a half-float's rounding), positions within DATASET_MAX_COORD metres of the origin. */
#define DATASET_COLOR_EPS 1e-3
#define DATASET_MAX_COORD 1e5

typedef struct dataset_circle {
    double radius, height; /* metres */
    int dense;             /* views on this circle */
    int sparse_every;      /* the sparse set: every K-th dense view of the circle */
} dataset_circle;

typedef struct dataset_view {
    int id;                /* == index in views[], capture order */
    int circle;            /* index into circles[] */
    int sparse;            /* 1 = also in the sparse set */
    int line;              /* line of the index it came from (0 if made in memory) */
    double azimuth;        /* nominal azimuth, degrees in [0, 360) */
    cam cam;               /* nominal camera: intrinsics + w2c as stored, c2w derived */
    char file[DATASET_PATH_MAX]; /* as written in the index (relative to its folder) */
    char path[DATASET_PATH_MAX]; /* folder/file */
    uint32_t crc;          /* CRC-32 of the file (core/checksum.h), when the dataset has_sums */
} dataset_view;

/* What the folder and its index were when dataset_open read them: a dataset replaced while in
 * use (`capture --force` swaps in a new folder; a new views.txt) no longer matches. */
typedef struct dataset_ident {
    int set;               /* 0: made in memory, nothing to compare */
    uint64_t dir_dev, dir_ino, index_ino;
    int64_t index_size, index_mtime_s, index_mtime_ns;
} dataset_ident;

typedef struct dataset {
    char dir[DATASET_PATH_MAX];
    /* Imports only: the rigid map from the source's world into ldir's (p_ldir = source * p_src);
     * views.txt line `source M00..M33` before `circles`. has_source = 0: captures (identity). */
    int has_source;
    m4 source;
    /* Imports with --views-only: views off their circles (line `views-only`); prep refuses, the
     * view-based render modes take the nominal azimuths as measured. */
    int views_only;
    /* 1: the index is version 2, every view's crc is known and the index's own checksum held;
     * 0: a version 1 index (an older ldir's), nothing to verify the files against. */
    int has_sums;
    int ncircles;
    dataset_circle circles[SCENE_MAX_RIGS];
    int nviews, nsparse;
    dataset_view *views;   /* nviews entries */
    dataset_ident ident;   /* dataset_open's */
} dataset;

/* One view's pixels in memory (row 0 at the top, pixel (i, j) at index j * w + i). Where valid is
 * 0, rgb, depth, pos and nrm are 0. */
typedef struct dataset_pixels {
    int w, h;
    float *rgb;            /* 3 per pixel, [0, 1] */
    unsigned char *valid;  /* 1 = the scanner returned a point (channel A) */
    float *depth;          /* camera depth along the optical axis (channel Z), > 0 where valid */
    float *pos;            /* 3 per pixel, world position (P.X, P.Y, P.Z) */
    float *nrm;            /* 3 per pixel world unit normal (N.*), NULL when the file has none */
} dataset_pixels;

/* Read and validate DIR/views.txt; every view file must exist. Records the folder's and the
 * index's identity (dataset_ident). A version 2 index must hold its own checksum ("views.txt:
 * checksum mismatch (index says X, file has Y)": an edit that still parses); the views' checksums
 * are verified when they are read (dataset_load_view, dataset_check_views). */
int dataset_open(const char *dir, dataset *ds, ldir_err *e);
/* LDIR_EIO "DATASET: changed while in use ..." if the folder or its views.txt is no longer the
 * one dataset_open read (another capture, import or edit replaced it); 0 if it is, or if ds was
 * not opened from disk. dataset_load_view calls it after every read, so a render or a prep never
 * mixes views of two datasets: it stops at the first view read after the change. */
int dataset_unchanged(const dataset *ds, ldir_err *e);
/* Parse an index file (views.txt or poses.txt: magic says which) without checking files.
 * view paths are made relative to the folder of file. */
int dataset_read_index(const char *file, const char *magic, dataset *ds, ldir_err *e);
void dataset_close(dataset *ds);
/* Allocate an empty dataset of n views (zeroed) for a writer. */
int dataset_alloc(dataset *ds, int nviews, ldir_err *e);
/* Write an index atomically (%.17g numbers: reading it back gives the same doubles). With
 * DATASET_MAGIC it is version 2: each view file, relative to the index's folder, is read back to
 * sum it (the views are written first), and the index's own checksum ends it; poses.txt
 * (DATASET_POSES_MAGIC) is version 1, without checksums. */
int dataset_write_index(const char *file, const char *magic, const dataset *ds, ldir_err *e);

int dataset_pixels_alloc(dataset_pixels *p, int w, int h, int with_normals, ldir_err *e);
void dataset_pixels_free(dataset_pixels *p);
/* Load view i, validating: the file's checksum against the index (has_sums), resolution equals
 * the index, channels present by name, A in {0, 1}, finite values and the physical ranges where
 * valid. Messages name the EXR file. The file is opened once
 * (img_read, capped at the index's resolution before any pixel is allocated); only a file larger
 * than the index says is probed again, to name its size. Several threads may load at once.
 * Then dataset_unchanged: a view read after the dataset was replaced is an error, not data. */
int dataset_load_view(const dataset *ds, int i, dataset_pixels *out, ldir_err *e);
/* A fingerprint of the dataset's contents, for what was made from it (prep's adaptive/): FNV-1a
 * (64 bits) over the bytes of views.txt and scene.scene (if present) and each view file's size.
 * A copy of the folder keeps it; another scene on the same rig, a re-import or an edited index
 * changes it. Reads the two text files (at most LEX_MAX_FILE each), stats the views. */
int dataset_fingerprint(const dataset *ds, uint64_t *out, ldir_err *e);
/* Before a job that will read them: every view file (sparse_only: of the sparse set) has the
 * checksum the index gives and opens as an image with the index's resolution and the channels a
 * view needs, R G B A Z P.X P.Y P.Z (headers only). A view whose checksum holds is the file ldir
 * wrote, and ldir writes only views inside the physical ranges (dataset_write_view), so it will
 * load. Without checksums (has_sums = 0) every view is loaded and checked whole instead. The
 * first bad view fails, named; so a render stops before its first frame instead of after the
 * frames whose views happened to be good. */
int dataset_check_views(const dataset *ds, int sparse_only, ldir_err *e);
/* Write one view EXR atomically (N.* only if p->nrm). opts as img_write (NULL = float, zip).
 * Refuses (LDIR_ERANGE, nothing written) pixels that dataset_load_view would refuse: a valid pixel
 * outside the physical ranges, A not 0 or 1. */
int dataset_write_view(const char *path, const dataset_pixels *p, const img_write_opts *opts,
                       ldir_err *e);

/* Bytes of the view files of the dense set (sparse_only = 0) or of the sparse set, as if it were
 * stored separately. -1 if a file cannot be stat'ed. */
int64_t dataset_bytes(const dataset *ds, int sparse_only);

/* Output folder protocol: tmp receives the temporary sibling name of dir (".NAME.tmpPID"). Fails
 * if dir exists and !force. */
int dataset_begin(const char *dir, int force, char *tmp, size_t n, ldir_err *e);
/* Rename tmp to dir (replacing an existing dir only if force). */
int dataset_commit(const char *tmp, const char *dir, int force, ldir_err *e);
void dataset_abort(const char *tmp);
/* Copy a file byte for byte (atomic). */
int dataset_copy_file(const char *from, const char *to, ldir_err *e);

#endif
