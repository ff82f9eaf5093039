/* merge.h: prep stage 4, patch merging (thesis 3.2.4) with a compact surface index.
 *
 * The thesis keeps one view in memory at a time and checks each new patch against the patches of
 * earlier views; the parts already held are redundant and dropped, the rest is kept. We hold the
 * surface seen so far as a hash set of world-space voxels whose edge is the capture's pixel
 * footprint (voxel = depth * pixel angle at the sampling circle, merge_voxel_scale times that), so
 * memory grows with the surface area, never with the number of views.
 *
 *     voxset held;  voxset_init(&held, voxel, &e);
 *     for each view, in capture order:
 *         rect_list kept = {0};
 *         merge_view(&view, &rects_of_view, &held, &params, &kept, &st, &e);  // appends to kept
 *         // kept: the new parts, grown by the overlap, re-rectangularised; now in held
 *     voxset_free(&held);
 *
 * Redundancy test: a pixel is held if its world point's voxel is in the index. merge_view inserts
 * each kept pixel's voxel together with its 26 neighbours (voxset_add_dilated), so "held"
 * means "an earlier kept sample lies within about one footprint": two views sample the same surface
 * at slightly different points, and an exact-voxel test would keep a salt-and-pepper of pixels
 * that earlier samples already represent.
 *
 * Overlap (merge_overlap_px = k, beyond the thesis): the dilation above means a view's new part
 * starts 1-3 voxels away from the earlier samples, which leaves 1-pixel seams between patches of
 * different views at render time. So before re-rectangularising, the view's not-held pixels are
 * grown by k pixels (8-neighbourhood, i.e. Chebyshev distance k measured along the surface) onto
 * its held pixels. A step from pixel p to neighbour q at pixel distance s (1 or sqrt 2) is taken
 * only if q is valid, lies in one of the view's rectangles, and |z_q - z_p| <= patch_dz * s * z_p
 * (the patch stage's depth-continuity test (c), scaled by the step length): the overlap never
 * crosses a depth jump. k = 0 is the plain 3.2.4 merge.
 *
 * The index is a voxset (core/voxset.h); prep also uses one for the dense set's surface
 * (completeness, coverage).
 */
#ifndef LDIR_PREP_MERGE_H
#define LDIR_PREP_MERGE_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/voxset.h"
#include "prep/normals.h"
#include "prep/rect.h"

typedef struct merge_stats {
    long rects_in;      /* rectangles offered */
    long rects_dropped; /* fully redundant */
    long rects_whole;   /* kept unchanged */
    long rects_split;   /* partly redundant: their new part was re-rectangularised */
    long rects_out;     /* rectangles appended */
    long px_in, px_redundant, px_kept;
    long px_overlap;    /* of px_kept: held pixels kept because the overlap reached them */
} merge_stats;

/* Stage 4 for one view: every rectangle of rects (from rect_patches on this view; they must not
 * overlap) is checked pixel by pixel against held; the not-held pixels of the whole view are then
 * grown by p->merge_overlap_px (see "Overlap" above). Per rectangle, in order: no pixel kept:
 * dropped. Every pixel kept: kept as is. Otherwise the kept pixels are cut again (rect_cut with
 * p->rect_min_area) and the pieces kept, with the rectangle's patch id. Then every pixel of the
 * appended rectangles goes into held (dilated). Reads p->rect_min_area, p->merge_overlap_px and
 * p->patch_dz (validated by the caller: params_validate). Appends to *kept; adds to *st (may be
 * NULL): px_kept = pixels of the appended rectangles, px_overlap = those of them that were held.
 * LDIR_ENOMEM. */
int merge_view(const prep_view *v, const rect_list *rects, voxset *held, const prep_params *p,
               rect_list *kept, merge_stats *st, ldir_err *e);

#endif
