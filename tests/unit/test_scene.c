/* test_scene.c: the scene parser (docs/scene-format.md): every directive, every rejection with
 * its code and line, the shipped scenes, and allocation failure. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/alloc.h"
#include "scene/scene.h"

#define EPS 1e-12

static char root[1024] = "."; /* repository root (found from argv[0] when not run from it) */

static int parse(const char *text, scene *s, ldir_err *e)
{
    memset(e, 0, sizeof *e);
    return scene_parse("t.scene", text, strlen(text), s, e);
}

/* Expect the parse to fail with code at line; nothing may stay allocated. */
static void expect_fail(const char *text, int code, int line)
{
    scene s;
    ldir_err e;
    int rc = parse(text, &s, &e);
    char want[32];
    snprintf(want, sizeof want, "t.scene:%d: ", line);
    if (rc != code || strncmp(e.msg, want, strlen(want)) != 0)
        print_error("text:\n%s\ngot code %d (%s) msg '%s', want code %d at '%s'\n", text, rc,
                    err_name(rc), e.msg, code, want);
    assert_int_equal(rc, code);
    assert_int_equal(e.code, code);
    assert_true(strncmp(e.msg, want, strlen(want)) == 0);
    assert_null(s.prims);
    assert_null(s.materials);
    assert_int_equal(s.nprims, 0);
}

#define MAT "material m color 0.5 0.5 0.5 texture checker 0.1 0 0 0\n"
#define RIG "rig circle radius 3 height 0.5 fov 30 res 64 48 dense 16 sparse_every 4\n"
#define SPH "sphere center 0 0.5 0 radius 0.5 material m\n"

static void test_every_directive(void **st)
{
    (void)st;
    const char *text =
        "# a comment line\n"
        "name demo   # trailing comment\n"
        "light 0 3 4\n"
        "ambient 0.4\n"
        "seed 42\n"
        "material a color 0.1 0.2 0.3 texture checker 0.05 0.9 0.8 0.7\n"
        "material b color 1 0 0.5 texture stripes 0.02 0 1 0\n"
        "material c color 0.5 0.5 0.5 texture noise 0.3\n"
        "material d color 0 0 0\n"
        "sphere center 1 2 3 radius 0.5 material a\n"
        "ellipsoid center -1 0 1 radii 0.1 0.2 0.3 material b\n"
        "capsule from 0 0 0 to 0 1 0 radius 0.05 material c\n"
        "cylinder from 0 0 0 to 1 0 0 radius 0.07 material d\n"
        "box min -1 -2 -3 max 1 2 3 material a\n"
        "rig circle radius 3 height 0.55 fov 30 res 296 222 dense 128 sparse_every 7\n"
        "rig circle radius 4 height 0.6 fov 20 res 100 50 dense 64 sparse_every 64\n"
        "walk inner 3 outer 4.5 ymin 0 ymax 1.2\n"
        "effect depth_noise 0.001\n"
        "effect turntable_jitter 0.5\n"
        "effect lift_jitter 0.002\n"
        "effect grazing_dropout 80\n";
    scene s;
    ldir_err e;
    assert_int_equal(parse(text, &s, &e), 0);
    assert_string_equal(s.name, "demo");
    assert_string_equal(s.path, "t.scene");
    assert_true(s.has_light);
    assert_true(fabs(s.light.x) < EPS && fabs(s.light.y - 0.6) < EPS && fabs(s.light.z - 0.8) < EPS);
    assert_true(fabs(s.ambient - 0.4) < EPS);
    assert_int_equal(s.seed, 42);

    assert_int_equal(s.nmaterials, 4);
    assert_string_equal(s.materials[0].name, "a");
    assert_int_equal(s.materials[0].tex, TEX_CHECKER);
    assert_true(fabs(s.materials[0].tex_size - 0.05) < EPS);
    assert_true(fabsf(s.materials[0].color[1] - 0.2f) < 1e-7f);
    assert_true(fabsf(s.materials[0].tex_color[2] - 0.7f) < 1e-7f);
    assert_int_equal(s.materials[1].tex, TEX_STRIPES);
    assert_true(fabs(s.materials[1].tex_size - 0.02) < EPS);
    assert_true(s.materials[1].tex_color[1] == 1.0f && s.materials[1].color[0] == 1.0f);
    assert_int_equal(s.materials[2].tex, TEX_NOISE);
    assert_true(fabs(s.materials[2].tex_size - 0.3) < EPS);
    assert_int_equal(s.materials[3].tex, TEX_NONE);

    assert_int_equal(s.nprims, 5);
    const scene_prim *p = s.prims;
    assert_int_equal(p[0].kind, PRIM_SPHERE);
    assert_int_equal(p[0].material, 0);
    assert_int_equal(p[0].line, 10);
    assert_true(p[0].a.x == 1 && p[0].a.y == 2 && p[0].a.z == 3 && p[0].radius == 0.5);
    assert_int_equal(p[1].kind, PRIM_ELLIPSOID);
    assert_int_equal(p[1].material, 1);
    assert_true(p[1].a.x == -1 && p[1].radii.x == 0.1 && p[1].radii.y == 0.2 && p[1].radii.z == 0.3);
    assert_int_equal(p[2].kind, PRIM_CAPSULE);
    assert_int_equal(p[2].material, 2);
    assert_true(p[2].b.y == 1 && p[2].radius == 0.05);
    assert_int_equal(p[3].kind, PRIM_CYLINDER);
    assert_int_equal(p[3].material, 3);
    assert_true(p[3].b.x == 1 && p[3].radius == 0.07);
    assert_int_equal(p[4].kind, PRIM_BOX);
    assert_true(p[4].a.x == -1 && p[4].a.z == -3 && p[4].b.y == 2 && p[4].b.z == 3);
    assert_int_equal(p[4].line, 14);

    assert_int_equal(s.nrigs, 2);
    assert_true(s.rigs[0].radius == 3 && s.rigs[0].height == 0.55 && s.rigs[0].fov == 30);
    assert_int_equal(s.rigs[0].w, 296);
    assert_int_equal(s.rigs[0].h, 222);
    assert_int_equal(s.rigs[0].dense, 128);
    assert_int_equal(s.rigs[0].sparse_every, 7);
    assert_int_equal(s.rigs[1].w, 100);
    assert_int_equal(s.rigs[1].sparse_every, 64);

    assert_true(s.walk.set && s.walk.has_y);
    assert_true(s.walk.inner == 3 && s.walk.outer == 4.5 && s.walk.ymin == 0 && s.walk.ymax == 1.2);
    assert_true(s.fx.depth_noise == 0.001 && s.fx.turntable_jitter == 0.5);
    assert_true(s.fx.lift_jitter == 0.002 && s.fx.grazing_dropout == 80);
    scene_free(&s);
    assert_null(s.prims);
    assert_null(s.materials);
    scene_free(&s); /* twice is harmless */
}

static void test_defaults(void **st)
{
    (void)st;
    scene s;
    ldir_err e;
    memset(&e, 0, sizeof e);
    const char *text = MAT SPH RIG "rig circle radius 5 height 0 fov 10 res 8 8 dense 1 sparse_every 1\n";
    assert_int_equal(scene_parse("some/dir/my_scene.v2.scene", text, strlen(text), &s, &e), 0);
    assert_string_equal(s.name, "my_scene"); /* base name up to the first dot */
    assert_false(s.has_light);
    assert_true(fabs(s.ambient - 0.25) < EPS);
    assert_int_equal(s.seed, 1);
    /* no walk: an annulus from the largest rig radius to 1.5 times it, no height limits */
    assert_false(s.walk.set);
    assert_false(s.walk.has_y);
    assert_true(fabs(s.walk.inner - 5) < EPS && fabs(s.walk.outer - 7.5) < EPS);
    assert_true(s.fx.depth_noise == 0 && s.fx.turntable_jitter == 0 && s.fx.lift_jitter == 0 &&
                s.fx.grazing_dropout == 0);
    scene_free(&s);
    /* the largest images a rig may have: 2^26 pixels, any side up to 16384 */
    const char *t1 = MAT SPH "rig circle radius 3 height 0.5 fov 30 res 16384 4096 dense 1 sparse_every 1\n"
                             "rig circle radius 3 height 0.5 fov 30 res 8192 8192 dense 1 sparse_every 1\n";
    assert_int_equal(parse(t1, &s, &e), 0);
    assert_int_equal(s.rigs[0].w, 16384);
    assert_int_equal(s.rigs[1].h, 8192);
    scene_free(&s);
    /* walk without heights */
    const char *t2 = MAT SPH RIG "walk inner 1 outer 2\n";
    assert_int_equal(parse(t2, &s, &e), 0);
    assert_true(s.walk.set && !s.walk.has_y && s.walk.inner == 1 && s.walk.outer == 2);
    scene_free(&s);
}

typedef struct bad_case {
    const char *text;
    int code, line;
} bad_case;

static void test_rejections(void **st)
{
    (void)st;
    static const bad_case cases[] = {
        {MAT "frobnicate 1 2\n" SPH RIG, LDIR_ESYNTAX, 2},
        {MAT "sphere center 0 0.5 radius 0.5 material m\n" RIG, LDIR_ESYNTAX, 2},   /* missing z */
        {MAT "sphere center 0 0.5 0 radius 0.5 material m 7\n" RIG, LDIR_ESYNTAX, 2}, /* extra */
        {MAT "sphere center 0 0.5 0 radius\n" RIG, LDIR_ESYNTAX, 2},
        {MAT "sphere center 0 0.5 0 radius 0.5\n" RIG, LDIR_ESYNTAX, 2}, /* no material */
        {MAT "sphere centre 0 0.5 0 radius 0.5 material m\n" RIG, LDIR_ESYNTAX, 2},
        {MAT "sphere center 0 nan 0 radius 0.5 material m\n" RIG, LDIR_ESYNTAX, 2},
        {MAT "sphere center 0 0 0 radius inf material m\n" RIG, LDIR_ESYNTAX, 2},
        {MAT "sphere center 0 0 0 radius 1e999 material m\n" RIG, LDIR_ESYNTAX, 2},
        {MAT "sphere center 0 0 0 radius 0x1p3 material m\n" RIG, LDIR_ESYNTAX, 2},
        {MAT "sphere center 0 0 0 radius -0.5 material m\n" RIG, LDIR_ERANGE, 2},
        {MAT "sphere center 0 0 0 radius 0 material m\n" RIG, LDIR_ERANGE, 2},
        /* physical ranges (SCENE_MAX_LEN, SCENE_MIN_LEN, CAM_MIN_FOV_DEG): all-zero views before */
        {MAT "sphere center 0 0 0 radius 1e308 material m\n" RIG, LDIR_ERANGE, 2},
        {MAT "sphere center 0 0 0 radius 1e-300 material m\n" RIG, LDIR_ERANGE, 2},
        {MAT "sphere center 0 1e300 0 radius 1 material m\n" RIG, LDIR_ERANGE, 2},
        {MAT "box min 0 0 0 max 1 1 2e4 material m\n" RIG, LDIR_ERANGE, 2},
        {MAT SPH "rig circle radius 3 height 0.5 fov 1e-300 res 64 48 dense 16 sparse_every 4\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 1e300 height 0.5 fov 30 res 64 48 dense 16 sparse_every 4\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 3 height -1e300 fov 30 res 64 48 dense 16 sparse_every 4\n",
         LDIR_ERANGE, 3},
        {MAT SPH RIG "walk inner 3 outer 1e300\n", LDIR_ERANGE, 4},
        /* UTF-8 text only, reported at the line of the first bad byte */
        {"name caf\xe9\n" MAT SPH RIG, LDIR_EFORMAT, 1},
        {MAT "# \xed\xa0\x80 a surrogate\n" SPH RIG, LDIR_EFORMAT, 2},
        {MAT SPH "# overlong \xc0\xaf\n" RIG, LDIR_EFORMAT, 3},
        {MAT "ellipsoid center 0 0 0 radii 1 -1 1 material m\n" RIG, LDIR_ERANGE, 2},
        {MAT "ellipsoid center 0 0 0 radii 1 1 material m\n" RIG, LDIR_ESYNTAX, 2},
        {MAT "capsule from 0 0 0 to 0 0 0 radius 1 material m\n" RIG, LDIR_EDEGENERATE, 2},
        {MAT "cylinder from 0 1 0 to 0 1 0 radius 1 material m\n" RIG, LDIR_EDEGENERATE, 2},
        {MAT "cylinder from 0 0 0 to 0 1 0 radius -1 material m\n" RIG, LDIR_ERANGE, 2},
        {MAT "box min 0 0 0 max 1 0 1 material m\n" RIG, LDIR_ERANGE, 2},
        {MAT "box min 0 0 2 max 1 1 1 material m\n" RIG, LDIR_ERANGE, 2},
        {SPH MAT RIG, LDIR_EMISSING, 1},                                 /* material used before defined */
        {MAT "sphere center 0 0 0 radius 1 material q\n" RIG, LDIR_EMISSING, 2},
        {MAT "\n" MAT SPH RIG, LDIR_ESYNTAX, 3},                         /* duplicate material */
        {"material m color 0.5 1.5 0.5\n" SPH RIG, LDIR_ERANGE, 1},
        {"material m color 0.5 -0.1 0.5\n" SPH RIG, LDIR_ERANGE, 1},
        {"material m color 0.5 0.5 0.5 texture checker 0.1 0 0\n" SPH RIG, LDIR_ESYNTAX, 1},
        {"material m color 0.5 0.5 0.5 texture checker 0 0 0 0\n" SPH RIG, LDIR_ERANGE, 1},
        {"material m color 0.5 0.5 0.5 texture wood 1\n" SPH RIG, LDIR_ESYNTAX, 1},
        {"material m color 0.5 0.5 0.5 texture noise 1 2\n" SPH RIG, LDIR_ESYNTAX, 1},
        {"material m color 0.5 0.5 0.5 texture image no_such_image.png\n" SPH RIG, LDIR_EMISSING, 1},
        {MAT "mesh no_such_mesh.obj\n" RIG, LDIR_EMISSING, 2},
        {MAT SPH "rig circle radius 3 height 0.5 fov 30 res 0 48 dense 16 sparse_every 4\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 3 height 0.5 fov 30 res 64 16385 dense 16 sparse_every 4\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 3 height 0.5 fov 30 res 64 48 dense 0 sparse_every 1\n",
         LDIR_ERANGE, 3},
        /* more than CAM_MAX_PIXELS = 2^26: 16384x16384 crashed OSMesa's readback */
        {MAT SPH "rig circle radius 3 height 0.5 fov 30 res 16384 16384 dense 16 sparse_every 4\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 3 height 0.5 fov 30 res 16384 4097 dense 16 sparse_every 4\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 3 height 0.5 fov 30 res 64 48 dense 4097 sparse_every 4\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 3 height 0.5 fov 30 res 64 48 dense 99999999999 sparse_every 4\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 3 height 0.5 fov 30 res 64 48 dense 16 sparse_every 17\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 3 height 0.5 fov 30 res 64 48 dense 16 sparse_every 0\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 3 height 0.5 fov 30 res 64 48 dense 16.5 sparse_every 4\n",
         LDIR_ESYNTAX, 3},
        {MAT SPH "rig circle radius 3 height 0.5 fov 180 res 64 48 dense 16 sparse_every 4\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 3 height 0.5 fov 0 res 64 48 dense 16 sparse_every 4\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 0 height 0.5 fov 30 res 64 48 dense 16 sparse_every 4\n",
         LDIR_ERANGE, 3},
        {MAT SPH "rig circle radius 3 height 0.5 fov 30 res 64 48 dense 16\n", LDIR_ESYNTAX, 3},
        {MAT SPH "rig line radius 3 height 0.5 fov 30 res 64 48 dense 16 sparse_every 4\n",
         LDIR_ESYNTAX, 3},
        {MAT SPH RIG RIG RIG RIG RIG RIG RIG RIG RIG, LDIR_ERANGE, 11},  /* 9 rigs */
        {MAT SPH RIG "walk inner 4 outer 3\n", LDIR_ERANGE, 4},
        {MAT SPH RIG "walk inner 3 outer 4 ymin 1 ymax 1\n", LDIR_ERANGE, 4},
        {MAT SPH RIG "walk inner 3 outer 4 ymin 1\n", LDIR_ESYNTAX, 4},
        {MAT SPH RIG "walk inner 0 outer 4\n", LDIR_ERANGE, 4},
        {MAT SPH RIG "walk inner 3 outer 4\nwalk inner 3 outer 4\n", LDIR_ESYNTAX, 5},
        {"light 0 0 0\n" MAT SPH RIG, LDIR_EDEGENERATE, 1},
        {"light 0 1\n" MAT SPH RIG, LDIR_ESYNTAX, 1},
        {"light 0 1 0\nlight 0 1 0\n" MAT SPH RIG, LDIR_ESYNTAX, 2},
        {"ambient 1.5\n" MAT SPH RIG, LDIR_ERANGE, 1},
        {"seed -1\n" MAT SPH RIG, LDIR_ERANGE, 1},
        {"seed 1.5\n" MAT SPH RIG, LDIR_ESYNTAX, 1},
        {"name a b\n" MAT SPH RIG, LDIR_ESYNTAX, 1},
        {"name 0123456789012345678901234567890123456789012345678901234567890123456789\n" MAT SPH RIG,
         LDIR_ERANGE, 1},
        {MAT SPH RIG "effect sparkle 1\n", LDIR_ESYNTAX, 4},
        {MAT SPH RIG "effect depth_noise -0.1\n", LDIR_ERANGE, 4},
        {MAT SPH RIG "effect grazing_dropout 90\n", LDIR_ERANGE, 4},
        {MAT SPH RIG "effect lift_jitter\n", LDIR_ESYNTAX, 4},
        {MAT SPH RIG "effect lift_jitter 0.1\neffect lift_jitter 0.1\n", LDIR_ESYNTAX, 5},
        {"", LDIR_EMISSING, 1},                                           /* empty file */
        {"# only\n# comments\n\n", LDIR_EMISSING, 3},
        {MAT RIG, LDIR_EMISSING, 2},                                      /* no primitive */
        {MAT SPH, LDIR_EMISSING, 2},                                      /* no rig */
        /* more tokens than the lexer holds */
        {MAT "sphere 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 "
             "30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 "
             "58 59 60 61 62 63 64 65 66 67 68 69 70\n" RIG,
         LDIR_ESYNTAX, 2},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++)
        expect_fail(cases[i].text, cases[i].code, cases[i].line);
}

static void test_binary_garbage(void **st)
{
    (void)st;
    /* a NUL byte on line 3 */
    static const char text[] = MAT SPH "ri\0g\xff\xfe garbage\n" RIG;
    scene s;
    ldir_err e = {0};
    assert_int_equal(scene_parse("t.scene", text, sizeof text - 1, &s, &e), LDIR_EFORMAT);
    assert_true(strncmp(e.msg, "t.scene:3: ", 11) == 0);
    assert_null(s.prims);
    /* the same from a file */
    char dir[] = "/tmp/ldir_test_scene_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char f[256];
    snprintf(f, sizeof f, "%s/bin.scene", dir);
    FILE *fp = fopen(f, "wb");
    assert_non_null(fp);
    fwrite(text, 1, sizeof text - 1, fp);
    fclose(fp);
    memset(&e, 0, sizeof e);
    assert_int_equal(scene_load(f, &s, &e), LDIR_EFORMAT);
    assert_true(strncmp(e.msg, f, strlen(f)) == 0 && e.msg[strlen(f)] == ':');
    assert_null(s.prims);
    unlink(f);
    /* a file that does not exist */
    snprintf(f, sizeof f, "%s/none.scene", dir);
    assert_int_equal(scene_load(f, &s, &e), LDIR_EMISSING);
    rmdir(dir);
}

/* mesh and texture image files resolve against the scene's folder; options in any order. */
static void test_mesh_and_image_paths(void **st)
{
    (void)st;
    char dir[] = "/tmp/ldir_test_scene_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char sub[300], obj[300], png[300], sc[300];
    snprintf(sub, sizeof sub, "%s/models", dir);
    assert_int_equal(mkdir(sub, 0777), 0);
    snprintf(obj, sizeof obj, "%s/models/thing.obj", dir);
    snprintf(png, sizeof png, "%s/wood.png", dir);
    snprintf(sc, sizeof sc, "%s/a.scene", dir);
    FILE *fp = fopen(obj, "w");
    assert_non_null(fp);
    fputs("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", fp);
    fclose(fp);
    fp = fopen(png, "w");
    assert_non_null(fp);
    fputs("x", fp);
    fclose(fp);
    char text[2048];
    snprintf(text, sizeof text,
             "material w color 1 1 1 texture image wood.png\n"
             "mesh models/thing.obj\n"
             "mesh models/thing.obj scale 2 material w rotate 10 20 30 at 1 2 3 fit 0.5\n"
             "mesh %s fit 1\n" RIG,
             obj);
    fp = fopen(sc, "w");
    assert_non_null(fp);
    fputs(text, fp);
    fclose(fp);

    scene s;
    ldir_err e = {0};
    assert_int_equal(scene_load(sc, &s, &e), 0);
    assert_string_equal(s.materials[0].tex_file, png);
    assert_int_equal(s.materials[0].tex, TEX_IMAGE);
    assert_int_equal(s.nprims, 3);
    const scene_prim *p = s.prims;
    assert_int_equal(p[0].kind, PRIM_MESH);
    assert_string_equal(p[0].file, obj);
    assert_int_equal(p[0].material, -1);
    assert_true(p[0].scale == 1 && p[0].fit == 0 && !p[0].has_at);
    assert_true(p[0].rotate_deg.x == 0 && p[0].rotate_deg.y == 0 && p[0].rotate_deg.z == 0);
    assert_string_equal(p[1].file, obj);
    assert_int_equal(p[1].material, 0);
    assert_true(p[1].scale == 2 && p[1].fit == 0.5 && p[1].has_at);
    assert_true(p[1].at.x == 1 && p[1].at.y == 2 && p[1].at.z == 3);
    assert_true(p[1].rotate_deg.x == 10 && p[1].rotate_deg.y == 20 && p[1].rotate_deg.z == 30);
    assert_string_equal(p[2].file, obj); /* absolute stays absolute */
    assert_true(p[2].fit == 1);
    scene_free(&s);

    /* in-memory text resolves against the folder of the name it is given */
    char fake[300];
    snprintf(fake, sizeof fake, "%s/virtual.scene", dir);
    const char *t2 = "mesh models/thing.obj\n" RIG;
    assert_int_equal(scene_parse(fake, t2, strlen(t2), &s, &e), 0);
    assert_string_equal(s.prims[0].file, obj);
    scene_free(&s);
    /* a folder is not a mesh; a repeated option and an unknown one are errors at their line */
    static const char *bad[] = {"mesh models\n" RIG, "mesh models/thing.obj fit 1 fit 2\n" RIG,
                                "mesh models/thing.obj spin 3\n" RIG,
                                "mesh models/thing.obj at 1 2\n" RIG,
                                "mesh models/thing.obj scale 0\n" RIG,
                                "mesh models/thing.obj material nope\n" RIG,
                                "mesh models/thing.obj fit 1e300\n" RIG,
                                "mesh models/thing.obj at 0 1e5 0\n" RIG};
    static const int codes[] = {LDIR_EMISSING, LDIR_ESYNTAX, LDIR_ESYNTAX, LDIR_ESYNTAX,
                                LDIR_ERANGE,   LDIR_EMISSING, LDIR_ERANGE,  LDIR_ERANGE};
    for (int i = 0; i < 8; i++) {
        memset(&e, 0, sizeof e);
        assert_int_equal(scene_parse(fake, bad[i], strlen(bad[i]), &s, &e), codes[i]);
        char want[400];
        snprintf(want, sizeof want, "%s:1: ", fake);
        assert_true(strncmp(e.msg, want, strlen(want)) == 0);
        assert_null(s.prims);
    }
    unlink(obj);
    unlink(png);
    unlink(sc);
    rmdir(sub);
    rmdir(dir);
}

/* Allocation failure anywhere: ENOMEM, nothing left allocated (ASan checks the leaks). */
static void test_alloc_failure(void **st)
{
    (void)st;
    /* enough primitives and materials to make the arrays grow more than once */
    char text[8192] = "";
    for (int i = 0; i < 20; i++) {
        char line[128];
        snprintf(line, sizeof line, "material m%d color 0.5 0.5 0.5 texture noise 0.1\n", i);
        strcat(text, line);
    }
    for (int i = 0; i < 40; i++) {
        char line[128];
        snprintf(line, sizeof line, "sphere center %d 0 0 radius 0.5 material m%d\n", i, i % 20);
        strcat(text, line);
    }
    strcat(text, RIG);
    int ok = 0;
    for (long n = 1; n < 100 && !ok; n++) {
        scene s;
        ldir_err e = {0};
        alloc_fail_at(n);
        int rc = scene_parse("t.scene", text, strlen(text), &s, &e);
        alloc_fail_at(0);
        if (rc == 0) {
            ok = 1;
            assert_int_equal(s.nprims, 40);
            scene_free(&s);
        } else {
            assert_int_equal(rc, LDIR_ENOMEM);
            assert_null(s.prims);
            assert_null(s.materials);
        }
    }
    assert_true(ok);
}

/* bounding box of an analytic primitive, for checks on the shipped scenes */
static void prim_bounds(const scene_prim *p, v3 *lo, v3 *hi)
{
    switch (p->kind) {
    case PRIM_SPHERE:
        *lo = v3_sub(p->a, v3_make(p->radius, p->radius, p->radius));
        *hi = v3_add(p->a, v3_make(p->radius, p->radius, p->radius));
        break;
    case PRIM_ELLIPSOID:
        *lo = v3_sub(p->a, p->radii);
        *hi = v3_add(p->a, p->radii);
        break;
    case PRIM_BOX:
        *lo = p->a;
        *hi = p->b;
        break;
    default: { /* capsule, and a cylinder conservatively */
        double r = p->radius;
        *lo = v3_make(fmin(p->a.x, p->b.x) - r, fmin(p->a.y, p->b.y) - r, fmin(p->a.z, p->b.z) - r);
        *hi = v3_make(fmax(p->a.x, p->b.x) + r, fmax(p->a.y, p->b.y) + r, fmax(p->a.z, p->b.z) + r);
        if (p->kind == PRIM_CYLINDER && p->a.x == p->b.x && p->a.z == p->b.z) {
            lo->y = fmin(p->a.y, p->b.y); /* vertical cylinder: flat caps */
            hi->y = fmax(p->a.y, p->b.y);
        }
    }
    }
}

static void load_shipped(const char *name, scene *s)
{
    char f[1200];
    snprintf(f, sizeof f, "%s/scenes/%s", root, name);
    ldir_err e = {0};
    int rc = scene_load(f, s, &e);
    if (rc) print_error("%s\n", e.msg);
    assert_int_equal(rc, 0);
}

static void test_shipped_scenes(void **st)
{
    (void)st;
    static const char *names[] = {"mannequin_rods.scene", "bear.scene", "duck.scene",
                                  "test_sphere.scene", "test_box.scene", "test_capsule.scene"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        scene s;
        load_shipped(names[i], &s);
        assert_true(s.nprims >= 1 && s.nrigs >= 1);
        /* every analytic surface carries texture detail */
        for (int k = 0; k < s.nprims; k++) {
            if (s.prims[k].kind == PRIM_MESH && s.prims[k].material < 0) continue;
            int t = s.materials[s.prims[k].material].tex;
            assert_true(t == TEX_CHECKER || t == TEX_STRIPES || t == TEX_NOISE || t == TEX_IMAGE);
        }
        /* the walk annulus starts at or outside every sampling circle (3.3.5) */
        for (int r = 0; r < s.nrigs; r++) assert_true(s.walk.inner >= s.rigs[r].radius);
        scene_free(&s);
    }
}

static void test_mannequin(void **st)
{
    (void)st;
    scene s;
    load_shipped("mannequin_rods.scene", &s);
    /* the thesis's rig: 296x222, 128 dense views, every 7th sparse */
    assert_int_equal(s.nrigs, 1);
    assert_int_equal(s.rigs[0].w, 296);
    assert_int_equal(s.rigs[0].h, 222);
    assert_int_equal(s.rigs[0].dense, 128);
    assert_int_equal(s.rigs[0].sparse_every, 7);
    assert_true(s.has_light && s.walk.set);
    /* a figure about 1 m tall standing at y = 0 on the axis, and two thin vertical rods */
    v3 lo = v3_make(1e9, 1e9, 1e9), hi = v3_make(-1e9, -1e9, -1e9);
    int rods = 0;
    for (int k = 0; k < s.nprims; k++) {
        const scene_prim *p = &s.prims[k];
        if (p->kind == PRIM_CYLINDER && p->radius <= 0.02 && p->b.y - p->a.y > 1.0) {
            rods++;
            assert_true(fabs(p->a.x - p->b.x) < EPS && fabs(p->a.z - p->b.z) < EPS);
            assert_true(p->a.z > 0.3); /* in front of the figure (azimuth 0 side) */
            continue;
        }
        v3 a, b;
        prim_bounds(p, &a, &b);
        lo = v3_make(fmin(lo.x, a.x), fmin(lo.y, a.y), fmin(lo.z, a.z));
        hi = v3_make(fmax(hi.x, b.x), fmax(hi.y, b.y), fmax(hi.z, b.z));
    }
    assert_int_equal(rods, 2);
    assert_true(fabs(lo.y) < 1e-9);
    assert_true(hi.y > 0.9 && hi.y < 1.1);
    assert_true(fabs(lo.x + hi.x) < 0.1 && fabs(lo.z + hi.z) < 0.2); /* on the axis */
    scene_free(&s);
}

/* Mutated shipped scenes (bytes flipped, lines cut, tokens swapped) never crash or leak: each
 * parse either succeeds or names the file and a line. ASan/UBSan make this a fuzz smoke test. */
static void test_fuzz_mutations(void **st)
{
    (void)st;
    char f[1200];
    snprintf(f, sizeof f, "%s/scenes/mannequin_rods.scene", root);
    FILE *fp = fopen(f, "rb");
    assert_non_null(fp);
    static char orig[65536];
    size_t n = fread(orig, 1, sizeof orig - 1, fp);
    fclose(fp);
    assert_true(n > 100);
    static char buf[65536];
    static const char junk[] = "0 -1e400 nan # \n\t\r\0 x .-e9 material sphere 16385 \xff";
    unsigned long rng = 12345;
    int ok = 0;
    for (int it = 0; it < 2000; it++) {
        memcpy(buf, orig, n);
        size_t len = n;
        int edits = 1 + it % 4;
        for (int k = 0; k < edits; k++) {
            rng = rng * 6364136223846793005UL + 1442695040888963407UL;
            size_t at = (size_t)(rng >> 33) % len;
            int op = (int)((rng >> 20) % 3);
            if (op == 0) {
                buf[at] = junk[(rng >> 40) % (sizeof junk - 1)];
            } else if (op == 1 && len > 1) { /* delete a run */
                size_t cut = 1 + (rng >> 45) % 12;
                if (at + cut > len) cut = len - at;
                memmove(buf + at, buf + at + cut, len - at - cut);
                len -= cut;
            } else { /* truncate */
                len = at;
            }
            if (len == 0) break;
        }
        scene s;
        ldir_err e = {0};
        int rc = scene_parse("t.scene", buf, len, &s, &e);
        if (rc == 0) {
            ok++;
            assert_true(s.nprims > 0 && s.nrigs > 0);
            scene_free(&s);
        } else {
            assert_true(strncmp(e.msg, "t.scene:", 8) == 0);
            assert_true(rc > 0 && rc < LDIR_E_COUNT);
            assert_null(s.prims);
            assert_null(s.materials);
        }
    }
    /* some mutations are harmless (inside comments), most are not */
    assert_true(ok > 0 && ok < 2000);
}


/* a and b describe the same scene: every field the parser fills, prims apart from their line in
 * the file. */
static void assert_same_scene(const scene *a, const scene *b)
{
    assert_string_equal(a->name, b->name);
    assert_int_equal(a->has_light, b->has_light);
    assert_memory_equal(&a->light, &b->light, sizeof a->light);
    assert_memory_equal(&a->light_given, &b->light_given, sizeof a->light_given);
    assert_true(a->ambient == b->ambient);
    assert_int_equal(a->seed, b->seed);
    assert_int_equal(a->nmaterials, b->nmaterials);
    assert_memory_equal(a->materials, b->materials, (size_t)a->nmaterials * sizeof *a->materials);
    assert_int_equal(a->nprims, b->nprims);
    for (int i = 0; i < a->nprims; i++) {
        scene_prim p = a->prims[i], q = b->prims[i];
        p.line = q.line = 0;
        assert_memory_equal(&p, &q, sizeof p);
    }
    assert_int_equal(a->nrigs, b->nrigs);
    for (int i = 0; i < a->nrigs; i++) {
        const scene_rig *r = &a->rigs[i], *t = &b->rigs[i];
        assert_true(r->radius == t->radius && r->height == t->height && r->fov == t->fov);
        assert_true(r->w == t->w && r->h == t->h && r->dense == t->dense && r->sparse_every == t->sparse_every);
    }
    assert_true(a->walk.set == b->walk.set && a->walk.inner == b->walk.inner && a->walk.outer == b->walk.outer);
    assert_true(a->walk.has_y == b->walk.has_y && (!a->walk.has_y || (a->walk.ymin == b->walk.ymin &&
                                                                      a->walk.ymax == b->walk.ymax)));
    assert_memory_equal(&a->fx, &b->fx, sizeof a->fx);
}

/* scene_format: parse(format(s)) is s, for a scene with every directive (odd numbers that a short
 * format would round, effects, a walk with heights, a mesh without material) and every shipped
 * scene; format is a fixed point; a file name with a blank is refused, not written broken. */
static void test_write_round_trip(void **st)
{
    (void)st;
    const char *text =
        "name odd\nlight 0.1 0.7 -0.3\nambient 0.333333333333\nseed 7\n"
        "material a color 0.1 0.2 0.3 texture checker 0.0500000001 0.9 0.8 0.7\n"
        "material b color 1 0 0.123456789 texture stripes 0.02 0 1 0\n"
        "material c color 0.5 0.5 0.5 texture noise 0.3\nmaterial d color 0 0 0\n"
        "sphere center 1.1 2.2 3.3 radius 0.1 material a\n"
        "ellipsoid center -1 0 1 radii 0.1 0.2 0.3 material b\n"
        "capsule from 0 0 0 to 0 1 0 radius 0.05 material c\n"
        "cylinder from 0 0 0 to 1 0 0 radius 0.07 material d\n"
        "box min -1 -2 -3 max 1 2 3 material a\n"
        "rig circle radius 3.0000000001 height 0.55 fov 30 res 296 222 dense 128 sparse_every 7\n"
        "rig circle radius 4 height 0.6 fov 20 res 100 50 dense 64 sparse_every 64\n"
        "walk inner 3.5 outer 4.5 ymin 0.1 ymax 1.2\n"
        "effect depth_noise 0.001\neffect grazing_dropout 80\n";
    scene a, b;
    ldir_err e = {0};
    assert_int_equal(parse(text, &a, &e), 0);
    char *t1 = NULL, *t2 = NULL;
    size_t n1 = 0, n2 = 0;
    assert_int_equal(scene_format(&a, &t1, &n1, &e), 0);
    assert_int_equal(scene_parse("elsewhere/t.scene", t1, n1, &b, &e), 0);
    assert_same_scene(&a, &b);
    assert_int_equal(scene_format(&b, &t2, &n2, &e), 0);
    assert_int_equal(n1, n2);
    assert_memory_equal(t1, t2, n1);
    free(t1);
    free(t2);
    scene_free(&a);
    scene_free(&b);

    static const char *names[] = {"mannequin_rods.scene", "bear.scene", "duck.scene",
                                  "test_sphere.scene", "test_box.scene", "test_capsule.scene"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        char f[1200], abs[PATH_MAX];
        snprintf(f, sizeof f, "%s/scenes/%s", root, names[i]);
        assert_non_null(realpath(f, abs));
        assert_int_equal(scene_load(abs, &a, &e), 0);
        assert_int_equal(scene_format(&a, &t1, &n1, &e), 0);
        if (scene_parse("/nowhere/copy.scene", t1, n1, &b, &e)) print_error("%s: %s\n", names[i], e.msg);
        assert_int_equal(e.code, 0);
        assert_same_scene(&a, &b);
        free(t1);
        scene_free(&a);
        scene_free(&b);
    }

    /* a mesh file under a folder with a blank cannot be one token */
    char dir[] = "/tmp/ldir_test_scene_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char sub[300], obj[400], sc[400];
    snprintf(sub, sizeof sub, "%s/a b", dir);
    assert_int_equal(mkdir(sub, 0777), 0);
    snprintf(obj, sizeof obj, "%s/m.obj", sub);
    snprintf(sc, sizeof sc, "%s/s.scene", sub);
    FILE *fp = fopen(obj, "w");
    assert_non_null(fp);
    fputs("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", fp);
    fclose(fp);
    const char *mt = "mesh m.obj\n" RIG;
    assert_int_equal(scene_parse(sc, mt, strlen(mt), &a, &e), 0);
    memset(&e, 0, sizeof e);
    t1 = (char *)1;
    assert_int_equal(scene_format(&a, &t1, &n1, &e), LDIR_ERANGE);
    assert_null(t1);
    assert_non_null(strstr(e.msg, "a blank or '#'"));
    assert_int_equal(scene_write(&a, sc, &e), LDIR_ERANGE);
    assert_int_equal(access(sc, F_OK), -1);
    scene_free(&a);
    unlink(obj);
    rmdir(sub);
    rmdir(dir);
}

int main(int argc, char **argv)
{
    (void)argc;
    /* run from the repository root, or anywhere: then walk up from the executable's folder */
    if (access("scenes/mannequin_rods.scene", R_OK) != 0 && argv[0]) {
        char probe[1300];
        snprintf(root, sizeof root, "%s", argv[0]);
        for (char *sl; (sl = strrchr(root, '/'));) {
            *sl = 0;
            snprintf(probe, sizeof probe, "%s/scenes/mannequin_rods.scene", root);
            if (access(probe, R_OK) == 0) break;
        }
        if (!strchr(argv[0], '/') || access(probe, R_OK) != 0) snprintf(root, sizeof root, ".");
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_directive),
        cmocka_unit_test(test_defaults),
        cmocka_unit_test(test_rejections),
        cmocka_unit_test(test_binary_garbage),
        cmocka_unit_test(test_mesh_and_image_paths),
        cmocka_unit_test(test_alloc_failure),
        cmocka_unit_test(test_shipped_scenes),
        cmocka_unit_test(test_mannequin),
        cmocka_unit_test(test_fuzz_mutations),
        cmocka_unit_test(test_write_round_trip),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
