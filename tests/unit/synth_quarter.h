/* synth_quarter.h: the analytic 2x-magnified plane of the footprint tests (test_ldi's
 * test_footprint_cells, test_recon's test_silhouette_not_grown): a frontal plane at camera depth 3
 * seen by a SYNTH_QSW x SYNTH_QSW source and a SYNTH_QLW x SYNTH_QLW LDI camera with the same pose
 * and field of view (fx doubles) and the LDI principal point moved by a quarter pixel; only source
 * columns 10..29 are valid. Source pixel i spans LDI x in [2i + 1/4, 2i + 9/4]. */
#ifndef LDIR_TEST_SYNTH_QUARTER_H
#define LDIR_TEST_SYNTH_QUARTER_H

#include "core/camera.h"
#include "render/ldi.h"

enum { SYNTH_QSW = 40, SYNTH_QLW = 80 };

/* Builds the LDI into *L (zeroed or built) and returns its camera in *lc. */
static inline void synth_quarter_ldi(ldi *L, cam *lc)
{
    ldir_err e = {0};
    cam sc;
    assert_int_equal(cam_turntable(&sc, 3.0, 0.0, 0.0, 40, SYNTH_QSW, SYNTH_QSW, &e), 0);
    assert_int_equal(cam_turntable(lc, 3.0, 0.0, 0.0, 40, SYNTH_QLW, SYNTH_QLW, &e), 0);
    lc->cx += 0.25;
    lc->cy += 0.25;
    static float rgb[3 * SYNTH_QSW * SYNTH_QSW], depth[SYNTH_QSW * SYNTH_QSW];
    static unsigned char valid[SYNTH_QSW * SYNTH_QSW];
    for (int p = 0; p < SYNTH_QSW * SYNTH_QSW; p++) {
        depth[p] = 3.0f; /* the plane z = 0 through the turntable axis: camera depth 3 everywhere */
        rgb[3 * p] = rgb[3 * p + 1] = rgb[3 * p + 2] = 0.5f;
        valid[p] = (unsigned char)(p % SYNTH_QSW >= 10 && p % SYNTH_QSW < 30);
    }
    ldi_view v = {.c = &sc, .rgb = rgb, .depth = depth, .valid = valid};
    assert_int_equal(ldi_build(L, lc, &v, 1, NULL, &e), 0);
}

#endif
