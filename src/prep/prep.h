/* prep.h: `ldir prep`, the adaptive sampling pipeline end to end (thesis chapter 3, 4.3;
 * docs/prep-pipeline.md).
 *
 *     prep_params p; params_defaults(&p);            // or params_load(file, &p, &e)
 *     prep_report r;
 *     if (prep_run("out/ds", &p, debug_dir_or_NULL, &r, &e)) ...   // writes out/ds/adaptive/
 *     prep_opts o = {.threads = 2};                  // zero = defaults: 1 thread, no view cache
 *     if (prep_run_ex("out/ds", &p, NULL, &o, &r, &e)) ...         // the same, with options
 *
 * Output, DATASET/adaptive/ (built in DATASET/.adaptive.tmpPID and swapped in whole at the end; on
 * failure an earlier adaptive/ is left as it was):
 *     patches.bin   the kept patches (store.h), patch id = store index
 *     lookup.bin    the patch lookup table (lookup.h), one table per distinct circle radius
 *     report.json   counts after each stage, bytes against the dense and sparse sets,
 *                   completeness, seconds per stage (the fields of prep_report)
 * Memory: the views in flight (2 per thread: pixels, normals, patch labels), the compact surface
 * indices (merge.h), the kept patches' geometry (at most PREP_PATCH_GRID^2 sample points each)
 * and the view cache (vcache.h): pass 1 keeps each view's valid pixels (32 bytes each) until
 * prep_opts.cache_mb is reached, so passes 2 and 3 read those from memory and decode only the
 * views beyond the budget again. With cache_mb < 0 no view is kept: one view at a time, never the
 * dense cloud, at the price of up to three decodes per view.
 * Threads (prep_opts.threads, vpipe.h): per view, reading and stages 1-3 run in parallel; merging,
 * the dense set, selection, cutting and the coverage pass run in capture order in the calling
 * thread. The outputs are byte for byte the same for any number of threads and any cache size
 * (report.json differs only in "threads", "cache", "view_loads" and "seconds").
 * Interrupts (core/interrupt.h) are polled between views: LDIR_EINTERRUPTED, nothing left behind.
 *
 * Passes over the views (each goes through the views in capture order):
 *   1. per view: normals (4.3.2), patches (3.2.2), rectangles (3.2.3), merging (3.2.4); the dense
 *      surface voxels (for completeness) with the view that sees each best;
 *   -  per circle: contours (3.3.1), sampling arcs (3.3.3), sampling graph + sample set (3.3.4):
 *      each kept patch gets the chosen view of the lowest band it lies in;
 *   2. occlusion-aware selection (select_view.h) and cutting: the chosen views are loaded, each
 *      patch re-found there (bounding rectangle of its projected points) and cut if visible;
 *      patches that are not get the best view of their arc, or the view they were found in;
 *   3. coverage pass (beyond the thesis, coverage_pass = 1): dense surface voxels that no stored
 *      pixel represents get patches from the view that saw them best;
 *   -  lookup table (3.3.5), conservative: from every stored patch's own pixels and normals (coverage
 *      patches too; lookup_set_add_points); walk annulus and camera heights from DATASET/scene.scene.
 */
#ifndef LDIR_PREP_PREP_H
#define LDIR_PREP_PREP_H

#include <stdint.h>

#include "core/err.h"
#include "prep/params.h"

#define PREP_DIR "adaptive"
#define PREP_REPORT "report.json"
#define PREP_LOOKUP "lookup.bin"
/* prep's index of adaptive/ (prep_source.h): what it was made from (the fingerprint, each view's
 * set and CRC) and each file's CRC; the renderer refuses an adaptive/ made from other views. */
#define PREP_SOURCE "source.txt"
#define PREP_SOURCE_MAGIC "ldir-source"
/* At most this many sample points per axis represent a kept patch (re-finding, visibility). */
#define PREP_PATCH_GRID 12
/* Default view cache budget: 128 mannequin_rods views at 296x222 take about 40 MB. */
/* Default 0: one view in memory at a time, never the dense cloud (issue 3's memory rule); the
 * cache is an opt-in speed-up (--cache-mb N: measured 4.5 s -> 3.0 s for mannequin_rods). */
#define PREP_CACHE_MB 0
#define PREP_MAX_CACHE_MB (1 << 20)
#define PREP_MAX_THREADS 64

/* Options that change how prep runs, never what it writes. Zero-initialised = defaults. */
typedef struct prep_opts {
    int threads;            /* 0 = 1; at most PREP_MAX_THREADS */
    int cache_mb;           /* view cache budget: 0 = PREP_CACHE_MB, < 0 = none */
    /* Called at each checkpoint after the per-view pass, with its name ("graph", "select",
     * "write", "lookup", "commit": the last one comes just before adaptive/ is replaced), then
     * SIGINT/SIGTERM are checked (core/interrupt.h). NULL = none; tests interrupt at a stage. */
    void (*on_checkpoint)(const char *name, void *arg);
    void *checkpoint_arg;
} prep_opts;

/* Seconds per stage, in report order. */
#define PREP_STAGES(X)                                                                              \
    X(load) X(normals) X(patches) X(rects) X(merge) X(contours) X(arcs) X(sgraph) X(select)       \
    X(cut) X(coverage) X(lookup) X(write)

typedef struct prep_report {
    int views, circles;
    int threads;
    long view_loads;        /* dataset_load_view calls over all passes */
    long cache_hits;        /* views passes 2 and 3 took from the view cache */
    long cache_views;       /* views the cache holds after pass 1 */
    int64_t cache_bytes;
    long dense_pixels;      /* valid pixels of all dense views */
    long patches;           /* stage 2, summed over views */
    long rects;             /* stage 3 */
    long merge_dropped, merge_whole, merge_split, kept_rects; /* stage 4 */
    long px_redundant, px_kept;
    long bands, edges, skipped_edges, empty_arcs, sample_views;
    long sel_chosen, sel_moved, sel_found, sel_unsampled;     /* where patches were cut from */
    long thesis_patches, thesis_pixels;  /* stored before the coverage pass */
    long coverage_patches, coverage_pixels;
    long final_patches, final_pixels;
    long dense_voxels;
    double voxel;                        /* metres */
    double completeness_thesis;          /* share of dense voxels covered before the coverage pass */
    double completeness;                 /* after it */
    int64_t bytes_store, bytes_lookup, bytes_dense, bytes_sparse;
    double walk_inner, walk_outer;
    long lookup_bands;
    long lookup_omni;                    /* patches listed in every cell of their bands */
    double lookup_mean_list;             /* mean patches per lookup cell (all circles and bands) */
/* seconds; the per-view stages (load, normals, patches, rects) are summed over threads */
#define PREP_STAGE_FIELD(name) double t_##name;
    PREP_STAGES(PREP_STAGE_FIELD)
#undef PREP_STAGE_FIELD
    double t_total;
} prep_report;

/* Run the pipeline on DATASET (dataset.h). debug_dir (may be NULL): patch maps per view
 * (patches_NNNN.png) and per band and circle an SVG of its contour, arcs and samples. */
int prep_run(const char *dataset_dir, const prep_params *p, const char *debug_dir, prep_report *r,
             ldir_err *e);
/* prep_run with options (o may be NULL). LDIR_EUSAGE for options out of range; LDIR_EINTERRUPTED
 * if a signal arrived (interrupt.h). */
int prep_run_ex(const char *dataset_dir, const prep_params *p, const char *debug_dir,
                const prep_opts *o, prep_report *r, ldir_err *e);

/* The report as JSON (what report.json holds); caller frees with free(). NULL on no memory. */
char *prep_report_json(const prep_report *r);

#endif
