/* complete.h: data completeness (`ldir eval --dataset`, `ldir bench`): the share of the surface
 * points the ground truth shows that a sample set of the dataset contains, counted on a grid of
 * surface voxels (core/voxset.h). It separates missing data (the sampling's fault) from
 * holes the renderer leaves in data it has (the reconstruction's fault). docs/eval.md.
 *
 *     double vox = compl_voxel(&ds);                 // the capture's pixel footprint, metres
 *     voxset T;  voxset_init(&T, vox, &e);
 *     for each truth frame: compl_add_truth(&T, &truth_img, path, &e);  // A and P.X, P.Y, P.Z
 *     compl_report r;
 *     if (compl_measure(&ds, &T, &r, &e)) ...        // dense, sparse (views' sparse flags) and,
 *                                                    // if DATASET/adaptive/ exists, its store
 *     voxset_free(&T);
 * or all in one: compl_run(&ds, "t.####.exr", frames, n, &r, &e).
 *
 * Rule: a truth voxel (one holding the world point of a truth-covered pixel) is *present* in a
 * set when a sample of the set lies in it or in one of its 26 neighbours: two sample sets of one
 * surface hit it at slightly different points (the same tolerance as prep's merging, merge.h).
 * share = present truth voxels / truth voxels (NaN when the truth shows no surface).
 * Samples: dense = every valid pixel of every view (P.*), sparse = those of the views flagged
 * sparse, adaptive = every valid pixel of every stored patch, unprojected with its view's
 * camera from its depth (what the renderer warps).
 * Lower-level pieces (tests): compl_sampler collects one set.
 */
#ifndef LDIR_EVAL_COMPLETE_H
#define LDIR_EVAL_COMPLETE_H

#include "core/err.h"
#include "core/voxset.h"
#include "data/dataset.h"
#include "image/image.h"

typedef struct compl_set {
    int available;   /* 0: this set does not exist in the dataset (no adaptive/) */
    long samples;    /* sample points offered */
    long voxels;     /* distinct voxels they occupy */
    long present;    /* truth voxels present in the set */
    double share;    /* present / truth voxels */
} compl_set;

typedef struct compl_report {
    double voxel;        /* metres */
    long truth_voxels;
    compl_set dense, sparse, adaptive;
} compl_report;

/* One sample set: exact voxels (to add each only once) and their dilation (the test). */
typedef struct compl_sampler {
    voxset exact, dilated;
    long samples;
} compl_sampler;

/* Edge of the voxel: the finest pixel footprint at a sampling circle, min radius / fx over the
 * views (as prep with merge_voxel_scale 1). 0 for a dataset without views. */
double compl_voxel(const dataset *ds);
/* Add the world points (P.X, P.Y, P.Z) of the covered pixels (A > 0.5) of one truth frame.
 * LDIR_EFORMAT "NAME: no channel P.X ..." when the frame lacks them; LDIR_ENOMEM. */
int compl_add_truth(voxset *t, const img *truth, const char *name, ldir_err *e);

int compl_sampler_init(compl_sampler *s, double voxel, ldir_err *e);
int compl_sampler_add(compl_sampler *s, double x, double y, double z, ldir_err *e);
void compl_sampler_free(compl_sampler *s);
/* Fill *out (available = 1) from the truth index t. */
void compl_sampler_score(const compl_sampler *s, const voxset *t, compl_set *out);

/* The three sets of ds against t (t->voxel is the grid). Errors: those of loading views and of
 * store_open (a damaged adaptive/ is an error, a missing one is available = 0). */
int compl_measure(const dataset *ds, const voxset *t, compl_report *r, ldir_err *e);
/* Truth frames pattern[frames[0..n-1]] (frames_name), then compl_measure. */
int compl_run(const dataset *ds, const char *truth_pattern, const long *frames, long n,
              compl_report *r, ldir_err *e);

#endif
