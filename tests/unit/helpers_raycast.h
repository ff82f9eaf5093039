/* helpers_raycast.h: a tiny CPU ray caster of analytic shapes for the prep tests (test_normals.c,
 * test_patch.c): no GL, exact hits and normals to compare prep's estimates with.
 *
 *   rc_shape sh[2] = {{.kind = RC_SPHERE, .a = {0, 0, 0}, .r = 0.3}, rc_rect(c, n, u, hu, hv)};
 *   double t; v3 n; int face;
 *   int k = rc_cast(sh, 2, o, d, &t, &n, &face);   // nearest shape hit along o + t d, or -1
 *
 * d need not be unit for the box, cylinder and rectangle; the sphere and capsule expect a unit d.
 * A hit counts only for t > RC_EPS (the ray starts at the camera). Ties between shapes go to the
 * first in the array. */
#ifndef LDIR_TEST_HELPERS_RAYCAST_H
#define LDIR_TEST_HELPERS_RAYCAST_H

#include "core/vmath.h"

enum { RC_SPHERE, RC_BOX, RC_CAPSULE, RC_CYL, RC_RECT };

typedef struct rc_shape {
    int kind;
    v3 a, b;    /* sphere: centre a; box: min a, max b; capsule: segment a-b;
                 * cylinder (vertical, body only): axis at x = a.x, z = a.z, y in [a.y, b.y];
                 * rect: centre a */
    double r;   /* sphere, capsule, cylinder radius */
    v3 n, u, v; /* rect: unit normal, unit tangents (rc_rect fills them); half sizes hu, hv */
    double hu, hv;
} rc_shape;

#define RC_EPS 1e-9

/* A rectangle centred at c with normal n, its u side along u (both normalised here), half sizes
 * hu, hv. */
rc_shape rc_rect(v3 c, v3 n, v3 u, double hu, double hv);
/* Whether ray o + t d hits s at t > RC_EPS; *t, the unit normal *n facing the ray's origin side
 * (box: the entry face's outward normal; rect: the side the ray comes from), and *face (box: 2 *
 * axis + 1 if the ray enters through the max face, else 2 * axis; other shapes 0). */
int rc_hit(v3 o, v3 d, const rc_shape *s, double *t, v3 *n, int *face);
/* The nearest hit over sh[0 .. nsh - 1]: its index (or -1, outputs untouched), t, normal, face. */
int rc_cast(const rc_shape *sh, int nsh, v3 o, v3 d, double *t, v3 *n, int *face);

#endif
