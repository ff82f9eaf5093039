/* params.h: every tunable of the prep stages (normals, patches, rectangles, and later contours,
 * arcs, visibility), with its default, its valid range and its meaning, defined once.
 *
 *     prep_params p;
 *     params_defaults(&p);                         // every field set to its documented default
 *     if (params_load("my.params", &p, &e)) ...    // optional: override some fields from a file
 *     ... normals_compute(&view, &p, ...), patch_categorise(..., &p, ...), rect_patches(..., &p, ...)
 *
 * File format (lex.h rules): one `NAME VALUE` per line, `#` comments, blank lines ignored. A name
 * may appear once per file; names not listed are refused. Errors come back as "FILE:LINE: what"
 * with LDIR_ESYNTAX (unknown or duplicate name, missing / extra / non-numeric value such as `nan`)
 * or LDIR_ERANGE (a number outside the parameter's range). On error *p may be partly updated.
 *
 * Adding a parameter for a later stage (e.g. an arc step or a visibility cell size) is one line in
 * PREP_PARAMS below: the field, the default, the parser, the range check and the listing follow.
 */
#ifndef LDIR_PREP_PARAMS_H
#define LDIR_PREP_PARAMS_H

#include <stddef.h>

#include "core/err.h"

/* X(type, name, default, lo, hi, doc): type is D (double) or I (int); [lo, hi] is closed. */
#define PREP_PARAMS(X)                                                                              \
    /* --- normals (thesis 4.3.2) --- */                                                            \
    X(D, normal_max_slope_deg, 84.0, 1.0, 89.9,                                                     \
      "a neighbour at pixel distance s is on the same surface only if its depth step |dz| <= "      \
      "tan(this) * s * z / f (z = depth, f = focal length in pixels): the step a surface tilted "   \
      "this far from the view ray makes")                                                          \
    X(D, normal_outlier_deg, 30.0, 1.0, 90.0,                                                       \
      "triangle normals farther than this from the consensus normal are dropped")                  \
    X(I, normal_min_triangles, 2, 1, 8,                                                             \
      "fewer consistent triangles than this: the pixel gets no normal")                            \
    /* --- patch categorisation (thesis 3.2.2, constraints a-d) --- */                              \
    X(D, patch_dn_theta_deg, 10.0, 0.0, 180.0,                                                      \
      "(a) largest polar-angle difference between the normals of two neighbouring pixels")          \
    X(D, patch_dn_phi_deg, 10.0, 0.0, 180.0,                                                        \
      "(a) largest azimuth difference, times sin(polar), between neighbouring normals")             \
    X(D, patch_spread_theta_deg, 30.0, 0.0, 180.0,                                                  \
      "(b) largest polar-angle range over a patch (running extremes)")                             \
    X(D, patch_spread_phi_deg, 30.0, 0.0, 360.0,                                                    \
      "(b) largest range over a patch of (azimuth - seed azimuth) * sin(polar)")                    \
    X(D, patch_dz, 0.02, 0.0, 10.0,                                                                 \
      "(c) largest depth step between neighbouring pixels, as a fraction of their depth")          \
    X(D, patch_fov_h_deg, 0.0, 0.0, 179.0,                                                          \
      "(d) horizontal field of view theta of eq. 3.1 in degrees; 0 = the view's camera")           \
    X(D, patch_fov_v_deg, 0.0, 0.0, 179.0,                                                          \
      "(d) vertical field of view phi of eq. 3.1 in degrees; 0 = the view's camera")               \
    X(D, circle_radius, 0.0, 0.0, 1e6,                                                              \
      "radius of the sampling circle (3.3.2) in metres; 0 = the camera's distance from the axis")  \
    /* --- rectangularisation (thesis 3.2.3) --- */                                                 \
    X(I, rect_min_area, 16, 1, 1 << 28,                                                             \
      "stop cutting a patch when its largest remaining rectangle has fewer pixels than this")    \
    /* --- merging, selection, coverage, lookup (prep.h) --- */                                     \
    X(D, merge_voxel_scale, 0.7, 0.25, 16.0,                                                        \
      "surface voxel edge (merging 3.2.4, completeness) as a multiple of the pixel footprint "     \
      "(smaller keeps more samples and fewer holes; docs/decisions.md has the choice of 0.7)")     \
    X(I, merge_overlap_px, 2, 0, 8,                                                                 \
      "merging 3.2.4: a view's kept pixels grow this many pixels (8-neighbourhood) into its "       \
      "redundant ones on the same surface (depth steps within patch_dz), so patches of "            \
      "neighbouring views overlap instead of leaving seams; 0 = no overlap")                        \
    X(D, select_min_visible, 0.9, 0.0, 1.0,                                                         \
      "a patch is cut from a view only if this share of its points is visible there")              \
    X(D, select_depth_tol, 0.02, 0.0, 1.0,                                                          \
      "a point is visible if the view's depth at its pixel is within this fraction of its depth")  \
    X(I, coverage_pass, 1, 0, 1,                                                                    \
      "1: patches for dense surface the thesis pipeline left uncovered (beyond the thesis)")       \
    X(I, lookup_nr, 4, 1, 1024, "lookup table cells along the radius of the walk annulus")         \
    X(I, lookup_nth, 128, 1, 4096, "lookup table cells around the circle")

typedef struct prep_params {
#define PREP_PARAM_FIELD_D double
#define PREP_PARAM_FIELD_I int
#define PREP_PARAM_FIELD(type, name, def, lo, hi, doc) PREP_PARAM_FIELD_##type name;
    PREP_PARAMS(PREP_PARAM_FIELD)
#undef PREP_PARAM_FIELD
} prep_params;

/* Set every field to its default. */
void params_defaults(prep_params *p);
/* Override fields from a params file (at most LEX_MAX_FILE bytes). */
int params_load(const char *path, prep_params *p, ldir_err *e);
/* The same from memory; name is used in messages. */
int params_parse_mem(const char *name, const char *text, size_t len, prep_params *p, ldir_err *e);
/* Check every field against its range (for structs built in code). LDIR_ERANGE names the field;
 * what (may be NULL) prefixes the message. */
int params_validate(const prep_params *p, const char *what, ldir_err *e);

/* The listing, for docs and `--help`: number of parameters, and the i-th name/doc/default. */
int params_count(void);
const char *params_name(int i);
const char *params_doc(int i);
double params_default(int i);

#endif
