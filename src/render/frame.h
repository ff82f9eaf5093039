/* frame.h: the per-frame driver of `ldir render` (thesis 3.4: reference selection, LDI generation,
 * warping). docs/render-cli.md has the rules; this header is the manual.
 *
 *     frame_opts o = { .mode = FRAME_SPARSE };          // 0 = defaults below
 *     frame_renderer r;
 *     if (frame_init(&r, &ds, &path, &o, &e)) ...        // ds and path must outlive r
 *     warp_out f = {0};
 *     warp_out_init(&f, r.w, r.h, &e);
 *     for (long k = a; k <= b; k++) {
 *         frame_stats st;
 *         if (frame_render(&r, k, &f, &st, &e)) ...       // f: rgb, a (coverage), z (render/warp.h)
 *     }
 *     warp_out_free(&f);
 *     frame_free(&r);
 *
 * Per frame k:
 *  1. references: a list of frame_ref (a view, or a patch: a pixel rectangle of one), from
 *     select_refs (render/select.h) for the sparse and dense sets, from adaptive_select
 *     (render/adaptive.h: lookup table + frustum cull, with the guard band below) for the adaptive
 *     mode (references = the patch ids, ascending);
 *  2. the schedule: frame k is drawn from the LDI built at the camera of its key frame key(k),
 *     defined by scanning the path from frame 0. The LDI of key frame m "covers" frame j when j's
 *     camera is within the thresholds of m's (frame_moved) and j's reference list equals m's
 *     (adaptive mode: j's own patch list is a subset of the set of m's LDI, see step 3). A run
 *     starts at frame s; its key m is the last frame in s..s + FRAME_LOOKAHEAD_MAX whose LDI
 *     covers every frame s..m (looking ahead: the key sits in the middle of its run, so runs are up
 *     to twice as long while every frame stays within the thresholds of its LDI camera; the bound
 *     keeps finding a key linear in the path on slow paths); frames after m stay in the run
 *     while m's LDI covers them; the first one it does not cover starts the next run. key(k) may
 *     come after k. It depends only on the path and the dataset, never on which frames were
 *     rendered before, so any frame range gives the same pixels as the whole path. A frame whose
 *     camera is on the pixel grid of a view the mode draws from (cam_same_grid; the sparse set
 *     for sparse and splat, every view for dense and adaptive) is always a key: the lookahead
 *     stops there, and the frames after it start the next run; its LDI then holds that view's
 *     pixels unresampled (ldi.h, "Exact inputs"). (The scan
 *     resumes from the last frame asked when frames come in increasing order: cameras and
 *     selection only, cheap: the last FRAME_MEMO selections are remembered by frame, and in
 *     adaptive mode "j's list is a subset" is decided from the key's adaptive_cover without
 *     selecting j's list, adaptive_covers: about one wide selection per run.);
 *  3. the LDI: camera = key frame's camera grown by a guard band (ldi_cam_guard), built from the key
 *     frame's references (ldi_build); rebuilt only when key(k) changes. Adaptive mode builds it
 *     from adaptive_select_wide at the key camera, widened by the regeneration thresholds (angle,
 *     distance ratio): the patches of every lookup cell a frame of the run may query, so frames
 *     move through several cells on one LDI. Views and patches are
 *     loaded through a byte-limited LRU cache (render/cache.h, o.cache_bytes). A patch enters the
 *     LDI as a depth image of its own: the view's camera with the principal point moved by
 *     (-x0, -y0) and the patch's size (so eq. 3.4's C_view is the view's pose and intrinsics);
 *  4. warp into the frame's own camera: RECON_POINTS is warp_frame (the thesis's point warp),
 *     RECON_FOOT warp_frame_recon's crack-free footprints, RECON_BLEND the same footprints of one
 *     surface blended (the adaptive default: patches cut from views at other angles are magnified
 *     in the frame, and blending their footprints hides the seams; docs/decisions.md);
 *     FRAME_SPLAT (the sparse set with normals)
 *     draws Shade et al.'s splats (render/splat.h). A pixel nothing reached is a hole (a = 0).
 * FRAME_MESH has no LDI: every frame draws its own proximal sparse views (step 1 at the frame's
 * camera) as depth meshes (render/meshmode.h); key(k) = k, regenerated = 1. Its GL context is the
 * renderer's: one renderer per thread.
 */
#ifndef LDIR_FRAME_H
#define LDIR_FRAME_H

#include <stddef.h>

#include "data/dataset.h"
#include "core/camera.h"
#include "core/err.h"
#include "render/adaptive.h"
#include "render/cache.h"
#include "render/crack.h"
#include "render/ldi.h"
#include "render/meshmode.h"
#include "render/recon.h"
#include "render/splat.h"
#include "render/warp.h"
#include "scene/path.h"

enum { FRAME_SPARSE = 0, FRAME_DENSE = 1, FRAME_SPLAT = 2, FRAME_ADAPTIVE = 3, FRAME_MESH = 4 };
#define FRAME_NMODES 5
/* The one table of mode names (the CLI's --mode, --stats, reports): "sparse", "dense", "splat",
 * "adaptive", "mesh" for FRAME_SPARSE .. FRAME_MESH. frame_mode_name: NULL outside
 * 0 .. FRAME_NMODES-1; frame_mode_from_name: the FRAME_* of a name, -1 for any other text. */
const char *frame_mode_name(int mode);
int frame_mode_from_name(const char *name);

/* Regeneration thresholds (defaults). A new LDI when, seen from the object centre (the axis point
 * at the selected circle's height), the camera has turned by more than FRAME_REGEN_ANGLE_DEG, or
 * its distance changed by more than the ratio, or its optical axis turned by more than the angle,
 * or its focal length changed by more than the ratio (a zoom). 5 degrees is a quarter of the sparse
 * spacing (19.7 degrees): the LDI camera stays close to the frame camera, so few LDI-resampling
 * holes open, while an orbit at 3 degrees per frame shares one LDI over a run of three frames
 * (the key in the middle: the lookahead of the schedule above). */
#define FRAME_REGEN_ANGLE_DEG 5.0
#define FRAME_REGEN_DIST_RATIO 1.05
/* How far the schedule looks ahead for a run's key (frames after its first). Trying key m costs a
 * "covers" test of every frame s..m, so without a bound a slow camera (a run of thousands of
 * frames) made finding one key quadratic: 3000 frames over 6 degrees took 3.5 s before frame 0.
 * At 32 a key is at most 32 frames into its run, which then goes on while the key covers the
 * frames; a path at 3 degrees a frame (runs of 3) never reaches it. */
#define FRAME_LOOKAHEAD_MAX 32
/* LDI guard band: width / FRAME_GUARD_DIV pixels on every side (at least FRAME_GUARD_MIN). */
#define FRAME_GUARD_DIV 8
#define FRAME_GUARD_MIN 4

/* One reference: view id and the pixel rectangle [x0, x1) x [y0, y1) (all 0 = whole view); patch
 * = its id in the adaptive store, -1 for a whole view. */
typedef struct frame_ref {
    int view;
    int x0, y0, x1, y1;
    int patch;
} frame_ref;

typedef struct frame_opts {
    int mode;                /* FRAME_* */
    double window_deg;       /* 0 = SELECT_WINDOW_DEG */
    double regen_angle_deg;  /* 0 = FRAME_REGEN_ANGLE_DEG; < 0 = rebuild every frame */
    double regen_dist_ratio; /* 0 = FRAME_REGEN_DIST_RATIO (> 1) */
    int guard;               /* 0 = default above; < 0 = no guard band */
    int w, h;                /* output resolution (path_camera's override; 0 = the path's) */
    size_t cache_bytes;      /* reference cache limit; 0 = CACHE_DEFAULT_MB MiB (render/cache.h) */
    const adaptive_set *adaptive; /* FRAME_ADAPTIVE: shared patch set (threads); NULL = frame_init
                                     opens DATASET/adaptive itself */
    int adaptive_frustum;    /* 1: the own patch set selects by the frustum alone (frustum_only) */
    int recon;               /* 0 = the mode's default (adaptive: RECON_BLEND, others RECON_POINTS),
                                else 1 + RECON_* (render/recon.h); splat and mesh ignore it */
    ldi_opts ldi;            /* merging options (0 = ldi.h defaults); cull_back and eye are set by
                                the renderer from `cull` below */
    int cull;                /* back-face cull at LDI build (ldi.h): 0 = the mode's default (on for
                                adaptive, whose patches carry normals; off for the thesis's
                                baselines), 1 = on, -1 = off. Only pixels with a stored normal are
                                ever culled, so it is a no-op on views without normals. */
    int fill;                /* depth-aware crack fill after the warp (render/crack.h): 0 = the
                                mode's default (on for adaptive; off for the thesis's baselines
                                and mesh, so they stay what they were), 1 = on, -1 = off (mesh
                                ignores it) */
    int grad;                /* the blend kernel's colour step (render/recon.h; ldi.h "Colour
                                gradients"): 0 = the mode's default (on for adaptive, off for the
                                baselines), 1 = on, -1 = off; only RECON_BLEND uses it */
    int edge;                /* occlusion edges at LDI build (ldi.h, edge_cover): 0 = the mode's
                                default (on for adaptive, off for the baselines), 1 = on, -1 = off */
    int centre;              /* centre-ray colour at LDI build (ldi.h, centre_colour): 0 = default
                                (off in every mode: the landing-weighted mean; docs/decisions.md),
                                1 = on, -1 = off */
} frame_opts;

typedef struct frame_stats {
    double ms_select, ms_load, ms_ldi, ms_warp, ms_total; /* ms_total = all of frame_render */
    int refs;              /* references in the LDI drawn (views or patches) */
    int loaded;            /* views or patches read from disk this frame */
    uint32_t listed, culled; /* adaptive, key frame: patches the lookup listed, removed by the cull */
    uint32_t store_patches;  /* adaptive: the store's patch count (listed / store_patches: the share
                                of the store the lookup names for this LDI; prep/lookup.h) */
    size_t cache_bytes;    /* bytes resident in the cache after the frame */
    size_t samples;        /* LDI samples warped */
    int layers_max;        /* most layers in one LDI pixel */
    double layers_mean;    /* mean layers over non-empty LDI pixels */
    size_t holes;          /* output pixels with a = 0 (after the crack fill) */
    size_t filled, replaced; /* crack fill: holes closed, far pixels replaced (render/crack.h) */
    size_t holes_bbox;     /* holes inside the bounding box of the covered pixels */
    int regenerated;       /* 1 = the LDI was (re)built for this frame */
    long key;              /* the key frame whose LDI drew this frame */
} frame_stats;

/* Selections remembered by frame (the schedule scan asks for the same frame's set several times:
 * frame.c). A selection is a pure function of the frame's camera, so a remembered one is exact. */
#define FRAME_MEMO 8
typedef struct frame_memo {
    long k;                /* frame (-1: empty) */
    int wide;              /* 1: the set of an LDI built at frame k, 0: frame k's own */
    int n, cap;            /* references held, capacity of refs */
    unsigned long stamp;   /* last use (least recently used goes first) */
    adaptive_stats as;     /* adaptive mode: the selection's stats */
    frame_ref *refs;       /* [cap] */
    adaptive_cover cov;    /* adaptive mode, wide: its cover (adaptive.h) */
} frame_memo;

typedef struct frame_renderer {
    const dataset *ds;
    const campath *path;
    frame_opts o;          /* resolved */
    int w, h;              /* output resolution */
    /* schedule scan state: frames 0 .. scan_j assigned; the current run starts at run_s, its key
     * frame is scan_key (camera scan_cam, LDI reference set scan_refs) */
    long scan_j, scan_key, run_s;
    int scan_key_view;     /* 1: the key is on a view's grid (frame.c frame_on_view) */
    cam scan_cam;
    frame_ref *scan_refs;  /* [maxrefs] */
    int scan_n;
    int maxrefs;           /* capacity of the reference lists */
    /* the LDI held, built for key frame ldi_key (-1 = none) */
    long ldi_key;
    int ldi_nrefs;
    ldi L;
    cache cache;
    frame_ref *tmp_refs;   /* [maxrefs] scratch */
    frame_ref *cand_refs;  /* [maxrefs] scratch: a candidate key's set */
    ldi_view *bviews;      /* [maxrefs] scratch: an LDI build's views (allocated once, not a
                              fresh zeroed half megabyte per build) */
    cam *bpcams;           /* [maxrefs] scratch: their patch cameras */
    const adaptive_set *ad; /* FRAME_ADAPTIVE: o.adaptive or &own_ad */
    adaptive_set own_ad;
    uint32_t *pids;        /* [npatch] scratch for adaptive_select */
    meshmode *mesh;        /* FRAME_MESH */
    splat_lut lut;         /* FRAME_SPLAT */
    int recon;             /* RECON_* resolved */
    int cull;              /* 1: back-face cull at LDI build (resolved frame_opts.cull) */
    int fill;              /* 1: crack fill after the warp (resolved frame_opts.fill) */
    int grad;              /* 1: LDIs with colour gradients for RECON_BLEND (resolved frame_opts.grad) */
    int edge;              /* 1: LDIs with the occlusion-edge rule (resolved frame_opts.edge) */
    int centre;            /* 1: LDIs with centre-ray colours (resolved frame_opts.centre) */
    crack_buf crack;       /* its scratch (fill) */
    recon_buf rb;          /* RECON_BLEND's scratch */
    adaptive_stats ad_last; /* of the last adaptive_select in frame_refs */
    frame_memo memo[FRAME_MEMO];
    unsigned long memo_clock;
    adaptive_cover scan_cov, cand_cov; /* adaptive: covers of scan_refs and cand_refs */
} frame_renderer;

/* Errors: LDIR_EUSAGE (bad options),
 * LDIR_EMISSING (adaptive without DATASET/adaptive: "no adaptive data: run ldir prep"),
 * adaptive_open's, LDIR_ERANGE, LDIR_ENOMEM. On failure nothing is left allocated. */
int frame_init(frame_renderer *r, const dataset *ds, const campath *p, const frame_opts *o,
               ldir_err *e);
/* Camera of frame k at the output resolution. */
int frame_camera(const frame_renderer *r, long k, cam *c, ldir_err *e);
/* References of camera c, into refs[cap] (cap >= r->maxrefs is always enough); *n of them. */
int frame_refs(frame_renderer *r, const cam *c, frame_ref *refs, int cap, int *n, ldir_err *e);
/* 1 if camera b has moved past the thresholds relative to a (o resolved; centre = object centre). */
int frame_moved(const frame_opts *o, v3 centre, const cam *a, const cam *b);
/* key(k) of the schedule above. */
int frame_key(frame_renderer *r, long k, long *key, ldir_err *e);
/* Render frame k into f (r->w x r->h). st may be NULL. */
int frame_render(frame_renderer *r, long k, warp_out *f, frame_stats *st, ldir_err *e);
void frame_free(frame_renderer *r);

#endif
