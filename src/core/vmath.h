/* vmath.h: double-precision vectors and 4x4 matrices for set-up geometry (hot loops use their own
 * float copies). Matrices are row-major, act on column vectors: p' = M p, m[row][col]. */
#ifndef LDIR_VMATH_H
#define LDIR_VMATH_H

#include <math.h>

typedef struct v3 { double x, y, z; } v3;
typedef struct v4 { double x, y, z, w; } v4;
typedef struct m4 { double m[4][4]; } m4;

#define LDIR_PI 3.14159265358979323846
#define DEG2RAD(d) ((d) * (LDIR_PI / 180.0))
#define RAD2DEG(r) ((r) * (180.0 / LDIR_PI))

/* Angle reduction for any period p > 0 (2 * LDIR_PI for radians, 360 for degrees); NaN stays NaN.
 * ang_wrap:        a mod p in [0, p). fmod is exact; a negative remainder gets p added, which can
 *                  round up to p, and that maps to 0 so the range holds.
 * ang_wrap_signed: a mod p in (-p/2, p/2]: a half turn maps to +p/2, minus a half turn too. Exact
 *                  (the one correction of +-p is exact by Sterbenz' lemma).
 * ang_dist:        the angle between a and b, in [0, p/2]; symmetric in a and b. */
static inline double ang_wrap(double a, double p)
{
    double r = fmod(a, p);
    if (r < 0) r += p;
    return r >= p ? 0.0 : r;
}
static inline double ang_wrap_signed(double a, double p)
{
    double r = fmod(a, p);
    if (r > 0.5 * p) r -= p;
    if (r <= -0.5 * p) r += p;
    return r;
}
static inline double ang_dist(double a, double b, double p)
{
    double d = fmod(fabs(a - b), p);
    return d > 0.5 * p ? p - d : d;
}

static inline v3 v3_make(double x, double y, double z) { v3 r = {x, y, z}; return r; }
static inline v3 v3_add(v3 a, v3 b) { return v3_make(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline v3 v3_sub(v3 a, v3 b) { return v3_make(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline v3 v3_scale(v3 a, double s) { return v3_make(a.x * s, a.y * s, a.z * s); }
static inline double v3_dot(v3 a, v3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline v3 v3_cross(v3 a, v3 b)
{
    return v3_make(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
double v3_len(v3 a);
v3 v3_norm(v3 a); /* zero vector stays zero */

m4 m4_identity(void);
m4 m4_mul(m4 a, m4 b);
v4 m4_mul_v4(m4 a, v4 v);
v3 m4_mul_point(m4 a, v3 p); /* w = 1, no divide (affine use) */
v3 m4_mul_dir(m4 a, v3 d);   /* w = 0 */
m4 m4_transpose(m4 a);
/* General inverse by Gauss-Jordan with partial pivoting; returns 0, or -1 if singular. */
int m4_inverse(m4 a, m4 *out);
/* Rigid inverse (rotation + translation), exact for world-to-camera matrices. */
m4 m4_rigid_inverse(m4 a);
m4 m4_translate(v3 t);
m4 m4_rotate_x(double rad);
m4 m4_rotate_y(double rad);
m4 m4_rotate_z(double rad);
m4 m4_scale(v3 s);

#endif
