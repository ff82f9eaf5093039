/* crack.h: depth-aware fill of 1-pixel cracks in a warped frame (issue 4; docs/adaptive-quality.md,
 * "Crack fill, blended footprints"). The thesis (3.4.4) says an adaptively sampled LDI needs no
 * hole filling; in practice neighbouring kept samples sit on different view grids and leave 1-pixel
 * seams along patch borders, through which either nothing or a farther surface shows. This pass is
 * the cheap safety net after the warp: it only closes gaps whose both sides are one surface.
 *
 * Usage (f from warp_frame / warp_frame_recon / warp_frame_splat, render/warp.h):
 *     crack_buf b = {0};
 *     if (crack_buf_init(&b, f.w, &e)) ...      // LDIR_ERANGE (bad width), LDIR_ENOMEM; b owns O(w)
 *     crack_stats st;
 *     crack_fill(&f, &b, 0, &st);               // per frame, in place; no allocation; st may be NULL
 *     crack_fill_rows(&f, &b, 0, span, &st);    // the same, given f's row spans (warp.h), faster
 *     crack_buf_free(&b);
 * One crack_buf serves every frame up to its width (b.w >= f.w, asserted); not shareable between
 * threads at the same time.
 *
 * The rules, for pixel p with the four opposite-neighbour pairs left/right, up/down, up-left/
 * down-right and up-right/down-left. Only pairs whose two pixels lie inside the image count (a
 * border row has only left/right, a border column only up/down, a corner none). A pair *agrees* when
 * both pixels are covered (a != 0), both depths are > 0 and |z1 - z2| <= tol * min(z1, z2).
 * 1. Fill: p is a hole (a == 0) and some pair agrees. Then p is a crack in one surface.
 * 2. Replace: p is covered, some pair agrees and both of its depths are nearer than p's by more
 *    than tol of their own depth (z_p > max(z1, z2) * (1 + tol)): p shows a farther surface through
 *    a crack in a nearer one. The "2 % of the truth depth" test of eval: with the neighbours taken
 *    as the truth, p is exactly what eval counts as a far wrong surface. A near pixel between two
 *    far ones is left alone (a thin near object in front of a surface is legitimate).
 * Either way p takes the best agreeing pair, i.e. the smallest relative depth difference
 * |z1 - z2| / min(z1, z2) (ties: the first in the order above): rgb and z become the pair's
 * averages, a = 1, src = the src of the nearer of the two (equal depths: the smaller src).
 * 3. Every decision reads the input frame only (the pass keeps copies of the unmodified previous
 *    and current rows), so the result does not depend on scan order, and a filled pixel never seeds
 *    another fill: only 1-pixel cracks close. Wider gaps are missing data (prep's business: its
 *    patch overlap) and stay holes, except that a larger hole's corners, 1-pixel gaps along a diagonal, close (a
 *    2 x 2 hole closes completely, a 3 x 3 one keeps its plus-shaped middle). A 1-pixel-wide far
 *    feature seen between two agreeing near pixels (a slit of background between fingers) is
 *    indistinguishable from a crack and is replaced too.
 * If the input has no NaN, neither has the output (averages of finite values).
 */
#ifndef LDIR_CRACK_H
#define LDIR_CRACK_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "render/warp.h"

/* Default depth agreement, relative: 2 % of depth, the tolerance `ldir eval` uses for "wrong
 * surface", so a pixel this pass replaces is one eval would count wrong against its neighbours,
 * and two neighbours this pass joins are ones eval would accept as the same surface. */
#define CRACK_REL_TOL 0.02

typedef struct crack_stats {
    size_t filled;   /* holes closed (rule 1) */
    size_t replaced; /* covered far pixels overwritten (rule 2) */
} crack_stats;

/* Scratch: copies of two input rows (rgb, a, z, src) and one row of flags, memory O(w). */
typedef struct crack_buf {
    int w;          /* capacity: frames up to w pixels wide */
    float *f;       /* 2 rows x (3 + 1 + 1) floats */
    uint32_t *src;  /* 2 rows */
    int32_t *flag;  /* 1 row: the pixels the fast rejects let through */
} crack_buf;

/* Allocate scratch for frames up to w pixels wide (1..CAM_MAX_RES, else LDIR_ERANGE; LDIR_ENOMEM). */
int crack_buf_init(crack_buf *b, int w, ldir_err *e);
void crack_buf_free(crack_buf *b);

/* Close 1-pixel cracks of f in place by the rules above. rel_tol 0 means CRACK_REL_TOL; it must be
 * finite and >= 0 (a bug otherwise, asserted). st (may be NULL) is overwritten with this frame's
 * counts. */
void crack_fill(warp_out *f, crack_buf *b, double rel_tol, crack_stats *st);
/* crack_fill for a frame whose row spans (warp.h: pixels of row y outside [span[2y], span[2y + 1])
 * are holes; 2 * f->h entries, e.g. recon_buf.span after RECON_BLEND) are known: the same result,
 * bit for bit, visiting only the pixels the rules can change (within one pixel of the spans of the
 * row and its two neighbours: crack_rows_reach). span NULL = crack_fill. span is not updated:
 * pixels the fill closes may lie outside it (a hole between covered pixels of the rows above and
 * below), though always inside crack_rows_reach. Spans wrong for f (a covered
 * pixel outside them) are a caller bug the pass cannot see: the result may then differ from
 * crack_fill's (it reads and writes only inside the frame and the scratch either way). */
void crack_fill_rows(warp_out *f, crack_buf *b, double rel_tol, const int32_t *span, crack_stats *st);
/* The pixels [*x0, *x1) of row y (0 <= y < h) that crack_fill_rows on a w x h frame with these
 * spans visits (x0 >= x1: none): every pixel it may change, so every pixel that may be covered
 * afterwards lies in it (span NULL: the whole row). A pass over the filled frame (frame.c's hole
 * count) can skip the rest. */
void crack_rows_reach(const int32_t *span, int w, int h, int y, int *x0, int *x1);

#endif
