/* camera.c: pinhole camera (see camera.h for every convention). */
#include "core/camera.h"

#include <math.h>

void cam_set_fov(cam *c, double fov_h_deg, int w, int h)
{
    c->w = w;
    c->h = h;
    c->fx = (w * 0.5) / tan(DEG2RAD(fov_h_deg) * 0.5);
    c->fy = c->fx;
    c->cx = w * 0.5;
    c->cy = h * 0.5;
}

void cam_set_pose(cam *c, m4 w2c)
{
    c->w2c = w2c;
    c->c2w = m4_rigid_inverse(w2c);
}

int cam_look_at(cam *c, v3 eye, v3 target, double fov_h_deg, int w, int h, ldir_err *e)
{
    if (!(fov_h_deg >= CAM_MIN_FOV_DEG && fov_h_deg < 180))
        return err_set(e, LDIR_ERANGE, NULL, 0, "fov %g is not in [%g, 180) degrees", fov_h_deg,
                       CAM_MIN_FOV_DEG);
    if (w < 1 || h < 1 || w > CAM_MAX_RES || h > CAM_MAX_RES)
        return err_set(e, LDIR_ERANGE, NULL, 0, "resolution %dx%d is not in 1..%d", w, h,
                       CAM_MAX_RES);
    if (!CAM_PIXELS_OK(w, h))
        return err_set(e, LDIR_ERANGE, NULL, 0, "resolution %dx%d is more than %ld pixels", w, h,
                       CAM_MAX_PIXELS);
    v3 fwd = v3_sub(target, eye);
    double len = v3_len(fwd);
    if (!(len > 0))
        return err_set(e, LDIR_EDEGENERATE, NULL, 0, "camera looks at its own position");
    fwd = v3_scale(fwd, 1.0 / len);
    if (fabs(fwd.y) >= cos(DEG2RAD(CAM_MIN_UP_ANGLE_DEG)))
        return err_set(e, LDIR_EDEGENERATE, NULL, 0,
                       "camera looks straight %s: no image up direction", fwd.y > 0 ? "up" : "down");
    /* x right = fwd x up_world; y down = fwd x right (so that x, y, z is right-handed). */
    v3 right = v3_norm(v3_cross(fwd, v3_make(0, 1, 0)));
    v3 down = v3_cross(fwd, right);
    m4 r = m4_identity();
    r.m[0][0] = right.x; r.m[0][1] = right.y; r.m[0][2] = right.z;
    r.m[1][0] = down.x;  r.m[1][1] = down.y;  r.m[1][2] = down.z;
    r.m[2][0] = fwd.x;   r.m[2][1] = fwd.y;   r.m[2][2] = fwd.z;
    r.m[0][3] = -v3_dot(right, eye);
    r.m[1][3] = -v3_dot(down, eye);
    r.m[2][3] = -v3_dot(fwd, eye);
    cam_set_fov(c, fov_h_deg, w, h);
    cam_set_pose(c, r);
    return 0;
}

int cam_turntable(cam *c, double radius, double height, double azimuth_deg, double fov_h_deg,
                  int w, int h, ldir_err *e)
{
    double a = DEG2RAD(azimuth_deg);
    v3 eye = v3_make(radius * sin(a), height, radius * cos(a));
    return cam_look_at(c, eye, v3_make(0, height, 0), fov_h_deg, w, h, e);
}

double cam_project(const cam *c, v3 pw, double *u, double *v)
{
    v3 pc = m4_mul_point(c->w2c, pw);
    if (pc.z != 0) {
        *u = c->fx * pc.x / pc.z + c->cx;
        *v = c->fy * pc.y / pc.z + c->cy;
    } else {
        *u = *v = 0;
    }
    return pc.z;
}

v3 cam_unproject(const cam *c, double u, double v, double depth)
{
    v3 pc = v3_make((u - c->cx) / c->fx * depth, (v - c->cy) / c->fy * depth, depth);
    return m4_mul_point(c->c2w, pc);
}

v3 cam_center(const cam *c) { return v3_make(c->c2w.m[0][3], c->c2w.m[1][3], c->c2w.m[2][3]); }

static int cam_whole_px(double d) { return fabs(d - nearbyint(d)) <= CAM_GRID_PX; }

int cam_same_grid(const cam *a, const cam *b)
{
    v3 ca = cam_center(a), cb = cam_center(b), dc = v3_sub(ca, cb);
    double s = fmax(fmax(v3_len(ca), v3_len(cb)), 1.0);
    if (!(v3_len(dc) <= CAM_GRID_REL * s)) return 0;
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++)
            if (!(fabs(a->w2c.m[r][k] - b->w2c.m[r][k]) <= CAM_GRID_REL)) return 0;
    if (!(fabs(a->fx - b->fx) <= CAM_GRID_REL * fabs(a->fx) && fabs(a->fy - b->fy) <= CAM_GRID_REL * fabs(a->fy)))
        return 0;
    return cam_whole_px(a->cx - b->cx) && cam_whole_px(a->cy - b->cy);
}

v3 cam_ray_dir(const cam *c, double u, double v)
{
    v3 d = v3_make((u - c->cx) / c->fx, (v - c->cy) / c->fy, 1.0);
    return v3_norm(m4_mul_dir(c->c2w, d));
}

m4 cam_proj_matrix(const cam *c)
{
    m4 k = m4_identity();
    k.m[0][0] = c->fx; k.m[0][2] = c->cx;
    k.m[1][1] = c->fy; k.m[1][2] = c->cy;
    return m4_mul(k, c->w2c);
}

double cam_fov_h_deg(const cam *c) { return RAD2DEG(2.0 * atan(c->w * 0.5 / c->fx)); }
double cam_fov_v_deg(const cam *c) { return RAD2DEG(2.0 * atan(c->h * 0.5 / c->fy)); }

void cam_exr_matrices(const cam *c, double world_to_camera[16], double world_to_ndc[16])
{
    /* column-vector forms, then transposed into OpenEXR's row-vector layout */
    m4 flip = m4_identity();
    flip.m[1][1] = -1.0;
    const m4 wc = m4_mul(flip, c->w2c);
    m4 ndc = {{{c->fx / c->w, 0, c->cx / c->w, 0},
               {0, c->fy / c->h, c->cy / c->h, 0},
               {0, 0, 0, 1},   /* z / w = 1 / depth: OpenEXR discards it */
               {0, 0, 1, 0}}}; /* w = depth */
    const m4 wn = m4_mul(ndc, c->w2c);
    for (int r = 0; r < 4; r++)
        for (int k = 0; k < 4; k++) {
            world_to_camera[4 * r + k] = wc.m[k][r];
            world_to_ndc[4 * r + k] = wn.m[k][r];
        }
}
