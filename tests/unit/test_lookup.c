/* test_lookup.c: visibility regions, the (band, r, theta) patch table, its lookup and its file
 * format (thesis 3.3.5, 3.5.2). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/le.h"
#include "core/vmath.h"
#include "prep/lookup.h"

static uint32_t rng_next(uint32_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 17;
    *s ^= *s << 5;
    return *s;
}
static double rng_unit(uint32_t *s) { return (rng_next(s) >> 8) / (double)(1u << 24); }

static void make_contours(const contour_patch *p, size_t n, contour_set *c)
{
    ldir_err e = {0};
    assert_int_equal(contour_form(p, n, c, &e), 0);
}

/* Whether any point of the cell list contains id. */
static int listed(const uint32_t *ids, uint32_t n, uint32_t id)
{
    for (uint32_t k = 0; k < n; k++) if (ids[k] == id) return 1;
    return 0;
}

static void test_wall_facing_plus_z(void **st)
{
    (void)st;
    contour_patch wall = {.id = 0, .ymin = 0, .ymax = 1, .seg = {-1, 0, 1, 0}, .nx = 0, .nz = 1};
    contour_set c;
    make_contours(&wall, 1, &c);
    lookup_set L;
    lookup_set_init(&L, 1);
    lookup_opts o = {.radius = 2, .r_in = 2, .r_out = 4, .nr = 4, .nth = 36};
    ldir_err e = {0};
    assert_int_equal(lookup_set_add(&L, &c, &o, &e), 0);
    lookup_result q;
    uint32_t n;
    /* right in front (azimuth 0 is +Z) and right behind */
    lookup_query_xz(&L, 0.5, 0.5, 0, 3, &q);
    assert_int_equal(q.band1 - q.band0, 1);
    assert_true(listed(lookup_list(&L, &q, q.band0, &n), n, 0));
    lookup_query_xz(&L, 0.5, 0.5, 0, -3, &q);
    lookup_list(&L, &q, q.band0, &n);
    assert_int_equal(n, 0);
    /* every cell: listed iff its azimuth span [10j, 10j + 10] meets the front, |az| <= 90 */
    for (uint32_t i = 0; i < 4; i++)
        for (uint32_t j = 0; j < 36; j++) {
            double az = DEG2RAD(10.0 * j + 5), r = 2.25 + 0.5 * i;
            lookup_query(&L, 0.5, 0.5, r, az, &q);
            assert_int_equal(q.ir, i);
            assert_int_equal(q.ith, j);
            assert_int_equal(q.flags, 0);
            const uint32_t *ids = lookup_list(&L, &q, q.band0, &n);
            int front = j <= 9 || j >= 26;
            assert_int_equal(n, front);
            if (front) assert_int_equal(ids[0], 0);
        }
    /* a y-range that misses the band touches nothing */
    lookup_query(&L, 1.5, 2.0, 3, 0, &q);
    assert_int_equal(q.band1, q.band0);
    lookup_set_free(&L);
    contour_free(&c);
}

/* Random edges, some crossing the annulus. */
static void random_patches(contour_patch *p, size_t n, uint32_t *rs, int nbands)
{
    for (size_t k = 0; k < n; k++) {
        double cx = 6 * rng_unit(rs) - 3, cz = 6 * rng_unit(rs) - 3, a = 2 * LDIR_PI * rng_unit(rs);
        double h = 0.1 + rng_unit(rs);
        p[k].id = (int)k;
        int b = (int)(rng_next(rs) % (uint32_t)nbands);
        p[k].ymin = b;
        p[k].ymax = b + 1 + (rng_next(rs) % 2);
        p[k].seg = (contour_seg){cx - h * cos(a), cz - h * sin(a), cx + h * cos(a), cz + h * sin(a)};
        double s = rng_unit(rs) < 0.5 ? 1 : -1;
        p[k].nx = -sin(a) * s;
        p[k].nz = cos(a) * s;
    }
}

/* n.(p - a) of an edge at world (x, z) */
static double front(const contour_edge *ed, double x, double z)
{
    return ed->nx * (x - ed->seg.x0) + ed->nz * (z - ed->seg.z0);
}

static void test_conservative_and_exact(void **st)
{
    (void)st;
    enum { NP = 30, NR = 5, NTH = 24 };
    uint32_t rs = 77;
    contour_patch p[NP];
    random_patches(p, NP, &rs, 3);
    contour_set c;
    make_contours(p, NP, &c);
    lookup_set L;
    lookup_set_init(&L, NP);
    lookup_opts o = {.radius = 1.5, .r_in = 1.5, .r_out = 5, .nr = NR, .nth = NTH};
    ldir_err e = {0};
    assert_int_equal(lookup_set_add(&L, &c, &o, &e), 0);
    const double dr = (o.r_out - o.r_in) / NR, dt = 2 * LDIR_PI / NTH;
    long missed = 0, listed_pairs = 0, confirmed = 0;
    for (size_t b = 0; b < c.nband; b++) {
        double ymid = 0.5 * (c.bands[b].y0 + c.bands[b].y1);
        for (int i = 0; i < NR; i++)
            for (int j = 0; j < NTH; j++) {
                double r0 = o.r_in + i * dr, t0 = j * dt;
                lookup_result q;
                lookup_query(&L, ymid, ymid, r0 + 0.5 * dr, t0 + 0.5 * dt, &q);
                assert_int_equal(q.band1 - q.band0, 1);
                assert_int_equal(q.band0, b);
                uint32_t n;
                const uint32_t *ids = lookup_list(&L, &q, (uint32_t)b, &n);
                for (size_t k = 0; k < c.bands[b].count; k++) {
                    const contour_edge *ed = &c.edges[c.band_edges[c.bands[b].first + k]];
                    int is_listed = listed(ids, n, (uint32_t)ed->id);
                    /* conservative: no point of the cell sees an unlisted patch */
                    for (int s = 0; s < 64; s++) {
                        double r = r0 + dr * rng_unit(&rs), t = t0 + dt * rng_unit(&rs);
                        if (front(ed, r * sin(t), r * cos(t)) >= 0 && !is_listed) missed++;
                    }
                    /* exact: a listed patch is seen from a corner or from the outer or inner arc
                     * point facing the normal, scanned densely along both arcs */
                    if (!is_listed) continue;
                    listed_pairs++;
                    double best = -INFINITY;
                    for (int s = 0; s <= 2000; s++) {
                        double t = t0 + dt * s / 2000.0;
                        double v0 = front(ed, r0 * sin(t), r0 * cos(t));
                        double v1 = front(ed, (r0 + dr) * sin(t), (r0 + dr) * cos(t));
                        best = fmax(best, fmax(v0, v1));
                    }
                    confirmed += best >= -1e-5;
                }
            }
    }
    assert_int_equal(missed, 0);
    assert_true(listed_pairs > 100);
    assert_int_equal(confirmed, listed_pairs);
    lookup_set_free(&L);
    contour_free(&c);
}

static void test_sector_exact_cases(void **st)
{
    (void)st;
    /* Half-plane z >= 3.97 (normal +Z through (0, 3.97)): the sector r in [3, 4], az in [-10, 10]
     * degrees reaches z = 4 only at az = 0, an interior point of the outer arc (no corner does). */
    double t0 = DEG2RAD(-10), t1 = DEG2RAD(10);
    assert_true(lookup_sector_sees(3, 4, t0, t1, 0, 3.97, 0, 1));
    assert_true(4 * cos(t1) < 3.97); /* the corners alone would have missed it */
    assert_false(lookup_sector_sees(3, 4, t0, t1, 0, 4.01, 0, 1));
    /* normal toward the axis, half-plane z <= 3.1: decided by the inner corners, 3 cos 10 deg */
    assert_true(lookup_sector_sees(3, 4, t0, t1, 0, 3.1, 0, -1));
    assert_false(lookup_sector_sees(3.2, 4, t0, t1, 0, 3.1, 0, -1));
}

static void test_dedupe_shares_lists(void **st)
{
    (void)st;
    enum { NP = 24, NR = 3, NTH = 16 };
    uint32_t rs = 4242;
    contour_patch p[NP];
    random_patches(p, NP, &rs, 4);
    contour_set c;
    make_contours(p, NP, &c);
    lookup_set L;
    lookup_set_init(&L, NP);
    lookup_opts o = {.radius = 2, .r_in = 2, .r_out = 6, .nr = NR, .nth = NTH};
    ldir_err e = {0};
    assert_int_equal(lookup_set_add(&L, &c, &o, &e), 0);
    const lookup_table *t = &L.circles[0];
    size_t ncell = (size_t)t->nband * NR * NTH;
    /* identical contents <=> identical list index; every stored list is used */
    unsigned char *used = calloc(t->nlist, 1);
    for (size_t a = 0; a < ncell; a++) {
        used[t->cell[a]] = 1;
        uint32_t la = t->cell[a], na = t->list_off[la + 1] - t->list_off[la];
        for (size_t b = a + 1; b < ncell; b++) {
            uint32_t lb = t->cell[b], nb = t->list_off[lb + 1] - t->list_off[lb];
            int same = na == nb && !memcmp(t->ids + t->list_off[la], t->ids + t->list_off[lb], na * 4);
            assert_int_equal(same, la == lb);
        }
    }
    for (uint32_t l = 0; l < t->nlist; l++) assert_true(used[l]);
    free(used);
    assert_true(t->nlist < ncell / 2); /* sharing actually happens on this scene */
    lookup_set_free(&L);
    contour_free(&c);

    /* a wall spanning two bands is listed by the same shared list in both where it is alone */
    contour_patch two[2] = {{.id = 0, .ymin = 0, .ymax = 2, .seg = {-1, 0, 1, 0}, .nz = 1},
                            {.id = 1, .ymin = 1, .ymax = 2, .seg = {-1, -0.5, 1, -0.5}, .nz = -1}};
    make_contours(two, 2, &c);
    assert_int_equal(c.nband, 2);
    lookup_set_init(&L, 2);
    assert_int_equal(lookup_set_add(&L, &c, &o, &e), 0);
    lookup_result q;
    lookup_query(&L, 0, 2, 4, 0, &q); /* azimuth 0: in front of wall 0, behind wall 1 */
    assert_int_equal(q.band1 - q.band0, 2);
    const lookup_table *t2 = &L.circles[0];
    size_t c0 = ((size_t)0 * NR + q.ir) * NTH + q.ith, c1 = ((size_t)1 * NR + q.ir) * NTH + q.ith;
    assert_int_equal(t2->cell[c0], t2->cell[c1]);
    /* lists: {} (band 0 behind wall 0), {0}, {1} (band 1 far behind), {0, 1} (band 1, cells
     * spanning azimuth 90 or 270 reach both z >= 0 and z <= -0.5): four, each stored once */
    assert_int_equal(t2->nlist, 4);
    lookup_set_free(&L);
    contour_free(&c);
}

static long query_ops(size_t np)
{
    contour_patch *p = calloc(np, sizeof *p);
    for (size_t k = 0; k < np; k++) {
        double a = 2 * LDIR_PI * (double)k / (double)np;
        /* all on one circle of radius 1 facing out; bands fixed: [0,1) and [1,2) */
        p[k] = (contour_patch){.id = (int)k, .ymin = (double)(k % 2), .ymax = (double)(k % 2) + 1,
                               .seg = {sin(a) - 0.01 * cos(a), cos(a) + 0.01 * sin(a),
                                       sin(a) + 0.01 * cos(a), cos(a) - 0.01 * sin(a)},
                               .nx = sin(a), .nz = cos(a)};
    }
    contour_set c;
    make_contours(p, np, &c);
    assert_int_equal(c.nband, 2);
    lookup_set L;
    lookup_set_init(&L, (uint32_t)np);
    lookup_opts o = {.radius = 2, .r_in = 2, .r_out = 4, .nr = 2, .nth = 8};
    ldir_err e = {0};
    assert_int_equal(lookup_set_add(&L, &c, &o, &e), 0);
    long ops = -1;
    uint32_t total = 0;
    for (int k = 0; k < 16; k++) {
        lookup_result q;
        lookup_query(&L, -1, 3, 2.5 + 0.1 * k, 0.4 * k, &q);
        assert_int_equal(q.band1 - q.band0, 2);
        if (ops < 0) ops = q.ops;
        assert_int_equal(q.ops, ops); /* same for every position too */
        for (uint32_t b = q.band0; b < q.band1; b++) {
            uint32_t n;
            lookup_list(&L, &q, b, &n);
            total += n;
        }
    }
    assert_true(total > 0);
    lookup_set_free(&L);
    contour_free(&c);
    free(p);
    return ops;
}

static void test_lookup_cost_independent_of_patch_count(void **st)
{
    (void)st;
    long a = query_ops(10), b = query_ops(1000);
    assert_true(a > 0);
    assert_int_equal(a, b);
}

static void test_circles_and_clamping(void **st)
{
    (void)st;
    contour_patch wall = {.id = 0, .ymin = 0, .ymax = 1, .seg = {-1, 0, 1, 0}, .nz = 1};
    contour_set c;
    make_contours(&wall, 1, &c);
    lookup_set L;
    lookup_set_init(&L, 1);
    lookup_opts o1 = {.radius = 2, .r_in = 2, .r_out = 4, .nr = 4, .nth = 8};
    lookup_opts o2 = {.radius = 4, .r_in = 4, .r_out = 8, .nr = 4, .nth = 8};
    ldir_err e = {0};
    assert_int_equal(lookup_set_add(&L, &c, &o1, &e), 0);
    assert_int_equal(lookup_set_add(&L, &c, &o2, &e), 0);
    assert_int_equal(lookup_set_add(&L, &c, &o1, &e), LDIR_EUSAGE); /* radius not ascending */
    lookup_result q;
    lookup_query(&L, 0, 0, 3, 0, &q);
    assert_int_equal(q.circle, 0);
    assert_int_equal(q.flags, 0);
    assert_int_equal(q.ir, 2);
    lookup_query(&L, 0, 0, 4, 0, &q); /* exactly on the second circle: it is the largest <= r */
    assert_int_equal(q.circle, 1);
    assert_int_equal(q.ir, 0);
    lookup_query(&L, 0, 0, 20, 0, &q);
    assert_int_equal(q.circle, 1);
    assert_int_equal(q.flags, LOOKUP_F_R_CLAMPED);
    assert_int_equal(q.ir, 3);
    lookup_query(&L, 0, 0, 1, 0, &q);
    assert_int_equal(q.circle, 0);
    assert_int_equal(q.flags, LOOKUP_F_R_CLAMPED | LOOKUP_F_CIRCLE_CLAMPED);
    assert_int_equal(q.ir, 0);
    lookup_query(&L, 0, 0, NAN, NAN, &q); /* never fails */
    assert_true(q.ir < 4 && q.ith < 8);
    lookup_query(&L, 0, 0, 3, -LDIR_PI / 8 + 1e-9, &q); /* negative azimuth wraps */
    assert_int_equal(q.ith, 7);
    lookup_set_free(&L);

    lookup_set_init(&L, 0); /* id 0 is out of range for 0 patches */
    assert_int_equal(lookup_set_add(&L, &c, &o1, &e), LDIR_EUSAGE);
    lookup_opts bad = {.radius = 2, .r_in = 3, .r_out = 3, .nr = 1, .nth = 1};
    lookup_set_init(&L, 1);
    assert_int_equal(lookup_set_add(&L, &c, &bad, &e), LDIR_EUSAGE);
    lookup_set_free(&L);
    contour_free(&c);
}

/* A two-circle table with several bands for the file tests. */
static void build_sample(lookup_set *L)
{
    enum { NP = 12 };
    uint32_t rs = 99;
    contour_patch p[NP];
    random_patches(p, NP, &rs, 3);
    contour_set c;
    make_contours(p, NP, &c);
    lookup_set_init(L, NP);
    lookup_opts o1 = {.radius = 2, .r_in = 2, .r_out = 5, .nr = 3, .nth = 12};
    lookup_opts o2 = {.radius = 5, .r_in = 5, .r_out = 9, .nr = 2, .nth = 20};
    ldir_err e = {0};
    assert_int_equal(lookup_set_add(L, &c, &o1, &e), 0);
    assert_int_equal(lookup_set_add(L, &c, &o2, &e), 0);
    contour_free(&c);
}

static void assert_sets_equal(const lookup_set *a, const lookup_set *b)
{
    assert_int_equal(a->npatch, b->npatch);
    assert_int_equal(a->ncircle, b->ncircle);
    for (uint32_t k = 0; k < a->ncircle; k++) {
        const lookup_table *s = &a->circles[k], *t = &b->circles[k];
        assert_true(s->radius == t->radius && s->r_in == t->r_in && s->r_out == t->r_out);
        assert_int_equal(s->nband, t->nband);
        assert_int_equal(s->nr, t->nr);
        assert_int_equal(s->nth, t->nth);
        assert_int_equal(s->nlist, t->nlist);
        assert_memory_equal(s->band_y, t->band_y, 16 * s->nband);
        assert_memory_equal(s->cell, t->cell, 4 * (size_t)s->nband * s->nr * s->nth);
        assert_memory_equal(s->list_off, t->list_off, 4 * ((size_t)s->nlist + 1));
        assert_memory_equal(s->ids, t->ids, 4 * (size_t)s->list_off[s->nlist]);
    }
}

static void test_file_round_trip(void **st)
{
    (void)st;
    lookup_set L, R;
    build_sample(&L);
    char dir[] = "/tmp/ldir_lookup_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[256];
    snprintf(path, sizeof path, "%s/lut.bin", dir);
    ldir_err e = {0};
    assert_int_equal(lookup_write(&L, path, &e), 0);
    assert_int_equal(lookup_read(path, 12, &R, &e), 0);
    assert_sets_equal(&L, &R);
    lookup_set_free(&R);
    assert_int_equal(lookup_read(path, 0, &R, &e), 0); /* 0: take the file's count */
    lookup_set_free(&R);
    assert_int_equal(lookup_read(path, 13, &R, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, path));
    assert_non_null(strstr(e.msg, "patches"));
    unlink(path);
    assert_int_equal(lookup_read(path, 12, &R, &e), LDIR_EMISSING);
    rmdir(dir);
    /* header: magic, version 2, little-endian counts */
    uint8_t *buf;
    size_t len;
    assert_int_equal(lookup_encode(&L, &buf, &len, &e), 0);
    assert_memory_equal(buf, "LDIRLUT", 8);
    assert_int_equal(buf[8], 2);
    assert_int_equal(buf[9] | buf[10] | buf[11], 0);
    assert_int_equal(buf[12], 12);
    assert_int_equal(buf[16], 2);
    ldir_free(buf);
    lookup_set_free(&L);
}

/* Decode a copy of buf with one change; expect LDIR_EFORMAT and words in the message. */
static void expect_bad_n(const uint8_t *buf, size_t len, size_t at, const uint8_t *patch, size_t plen,
                         const char *word, uint32_t npatch)
{
    uint8_t *b = malloc(len ? len : 1);
    memcpy(b, buf, len);
    if (patch) memcpy(b + at, patch, plen);
    lookup_set R;
    ldir_err e = {0};
    assert_int_equal(lookup_decode(b, len, "bad.lut", npatch, &R, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "bad.lut: "));
    if (!strstr(e.msg, word)) fail_msg("message '%s' lacks '%s'", e.msg, word);
    assert_int_equal(R.ncircle, 0);
    assert_null(R.circles);
    free(b);
}

static void expect_bad(const uint8_t *buf, size_t len, size_t at, const uint8_t *patch, size_t plen,
                       const char *word)
{
    expect_bad_n(buf, len, at, patch, plen, word, 12);
}

static void test_corrupt_files(void **st)
{
    (void)st;
    lookup_set L;
    build_sample(&L);
    uint8_t *buf;
    size_t len;
    ldir_err e = {0};
    /* the version 1 layout (fixed-size blocks): still read, so its checks are tested here */
    assert_int_equal(lookup_encode_version(&L, 1, &buf, &len, &e), 0);
    lookup_set R1;
    assert_int_equal(lookup_decode(buf, len, "v1.lut", 12, &R1, &e), 0);
    assert_sets_equal(&L, &R1);
    lookup_set_free(&R1);
    uint8_t w[4];
    /* truncated: shorter than the header, and a byte short of what the header says */
    expect_bad(buf, 10, 0, NULL, 0, "truncated");
    expect_bad(buf, len - 1, 0, NULL, 0, "truncated");
    expect_bad(buf, len, 0, (const uint8_t *)"LDIRLUX", 7, "magic");
    le_put_u32(w, 3);
    expect_bad(buf, len, 8, w, 4, "version");
    le_put_u32(w, 0);
    expect_bad(buf, len, 16, w, 4, "circles");
    le_put_u32(w, 100000);
    expect_bad(buf, len, 16, w, 4, "circles");
    /* offsets of circle 1's blocks: bands at +48, cells +56, lists +64, ids +72 */
    size_t rec1 = 32 + 88;
    uint8_t big[8] = {0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x7f};
    expect_bad(buf, len, rec1 + 56, big, 8, "outside the file");
    uint8_t zero[8] = {0};
    expect_bad(buf, len, rec1 + 72, zero, 8, "outside the file"); /* into the header */
    le_put_u32(w, 0x40000000u); /* nband so large the cells cannot fit */
    expect_bad(buf, len, rec1 + 24, w, 4, "outside the file");
    /* a patch id out of range given the known patch count: the first id of circle 0 */
    uint64_t off_ids0 = le_get_u64(buf + 32 + 72), off_cells0 = le_get_u64(buf + 32 + 56);
    uint64_t off_lists0 = le_get_u64(buf + 32 + 64);
    assert_true(le_get_u64(buf + 32 + 40) > 0); /* circle 0 stores some ids; the first belongs to a list */
    le_put_u32(w, 12);
    expect_bad(buf, len, (size_t)off_ids0, w, 4, "patch id 12 out of range");
    le_put_u32(w, 100000);
    expect_bad(buf, len, (size_t)off_cells0, w, 4, "list 100000 out of range");
    le_put_u32(w, 1);
    expect_bad(buf, len, (size_t)off_lists0, w, 4, "list offset");
    /* radius not finite, annulus inverted */
    uint8_t nanb[8] = {0, 0, 0, 0, 0, 0, 0xf8, 0x7f};
    expect_bad(buf, len, 32, nanb, 8, "radius");
    uint8_t hundred[8] = {0, 0, 0, 0, 0, 0, 0x59, 0x40}; /* r_in = 100 > r_out */
    expect_bad(buf, len, 32 + 8, hundred, 8, "annulus");
    /* the second circle's radius not above the first's */
    expect_bad(buf, len, rec1, buf + 32, 8, "not above");
    /* a nonzero reserved field */
    le_put_u32(w, 1);
    expect_bad(buf, len, 20, w, 4, "reserved");
    ldir_free(buf);
    lookup_set_free(&L);
}

static void test_fuzz_mutations(void **st)
{
    (void)st;
    lookup_set L;
    build_sample(&L);
    uint8_t *buf;
    size_t len;
    ldir_err e = {0};
    assert_int_equal(lookup_encode(&L, &buf, &len, &e), 0);
    uint8_t *b = malloc(len);
    uint32_t rs = 31337;
    int accepted = 0;
    for (int it = 0; it < 3000; it++) {
        memcpy(b, buf, len);
        int nflip = 1 + (int)(rng_next(&rs) % 4);
        for (int f = 0; f < nflip; f++) b[rng_next(&rs) % len] ^= (uint8_t)(1u << (rng_next(&rs) % 8));
        size_t n = it % 10 == 0 ? rng_next(&rs) % len : len;
        lookup_set R;
        int rc = lookup_decode(b, n, "fuzz.lut", 0, &R, &e);
        if (rc == 0) {
            /* whatever was accepted must be safe to query everywhere */
            accepted++;
            for (uint32_t c = 0; c < R.ncircle; c++) {
                const lookup_table *t = &R.circles[c];
                lookup_result q;
                lookup_query(&R, -1e9, 1e9, t->r_in + 0.5 * (t->r_out - t->r_in), 1.0, &q);
                for (uint32_t k = q.band0; k < q.band1; k++) {
                    uint32_t cnt;
                    const uint32_t *ids = lookup_list(&R, &q, k, &cnt);
                    for (uint32_t i = 0; i < cnt; i++) assert_true(ids[i] < R.npatch);
                }
            }
            lookup_set_free(&R);
        } else {
            assert_true(rc == LDIR_EFORMAT);
            assert_non_null(strstr(e.msg, "fuzz.lut: "));
        }
    }
    printf("fuzz: %d of 3000 mutated tables accepted (flips in doubles or unused bits)\n", accepted);
    free(b);
    ldir_free(buf);
    lookup_set_free(&L);
}

static void test_alloc_failures(void **st)
{
    (void)st;
    lookup_set L;
    build_sample(&L);
    uint8_t *buf;
    size_t len;
    ldir_err e = {0};
    assert_int_equal(lookup_encode(&L, &buf, &len, &e), 0);
    contour_patch p[6];
    uint32_t rs = 5;
    random_patches(p, 6, &rs, 2);
    contour_set c;
    make_contours(p, 6, &c);
    int failed = 0;
    for (long n = 1; n < 400; n++) {
        lookup_set A, R;
        lookup_set_init(&A, 6);
        lookup_opts o = {.radius = 2, .r_in = 2, .r_out = 5, .nr = 3, .nth = 12};
        alloc_fail_at(n);
        int rc = lookup_set_add(&A, &c, &o, &e);
        if (rc == 0) rc = lookup_decode(buf, len, "mem.lut", 0, &R, &e);
        alloc_fail_at(0);
        lookup_set_free(&A);
        if (rc == 0) { lookup_set_free(&R); break; }
        assert_int_equal(rc, LDIR_ENOMEM);
        failed++;
    }
    assert_true(failed > 5);
    contour_free(&c);
    ldir_free(buf);
    lookup_set_free(&L);
}

/* ---- conservative tables from surface points (lookup_set_add_points) ---- */

/* lookup_ring_interval against a dense scan of the ring: the interval holds exactly the azimuths
 * where some radius of the ring lies in the half-plane. */
static void test_ring_interval_exact(void **st)
{
    (void)st;
    uint32_t rs = 99;
    for (int it = 0; it < 200; it++) {
        const double r0 = 1 + 3 * rng_unit(&rs), r1 = it % 10 == 0 ? INFINITY : r0 + 2 * rng_unit(&rs);
        const double phi = 2 * LDIR_PI * rng_unit(&rs), beta = -6 + 12 * rng_unit(&rs);
        double A = -1;
        const int any = lookup_ring_interval(r0, r1, phi, beta, &A);
        for (int k = 0; k < 720; k++) {
            const double th = 2 * LDIR_PI * k / 720.0, cs = cos(th - phi);
            /* best r along the ray: r1 (or far away) where the cosine is positive, else r0 */
            const double best = cs > 0 ? (isinf(r1) ? (beta <= 0 ? 1 : INFINITY) : r1 * cs) : r0 * cs;
            const int in = isinf(best) ? 1 : best >= beta;
            double dth = fabs(fmod(th - phi + 3 * LDIR_PI, 2 * LDIR_PI) - LDIR_PI);
            const int claimed = any && dth <= A;
            if (in) assert_true(claimed); /* conservative */
            if (claimed && !in) assert_true(dth > A - 1e-6 || fabs(best - beta) < 1e-6); /* and tight */
        }
    }
}

static lookup_set points_table(const lookup_patch *p, size_t n, const lookup_point *pts, uint32_t npatch,
                               const lookup_opts *o, lookup_build_stats *bs)
{
    lookup_set L;
    lookup_set_init(&L, npatch);
    ldir_err e = {0};
    assert_int_equal(lookup_set_add_points(&L, p, n, pts, o, bs, &e), 0);
    return L;
}

/* Is id listed in some band that the query [ylo, yhi] at (x, z) returns? */
static int listed_at(const lookup_set *L, double ylo, double yhi, double x, double z, uint32_t id)
{
    lookup_result q;
    lookup_query_xz(L, ylo, yhi, x, z, &q);
    for (uint32_t b = q.band0; b < q.band1; b++) {
        uint32_t n;
        const uint32_t *ids = lookup_list(L, &q, b, &n);
        if (listed(ids, n, id)) return 1;
    }
    return 0;
}

/* A thin rod (radius 2 cm at the origin) sampled by a 3-pixel strip around azimuth 90: its points
 * face 60 to 120 degrees. The mean normal (90) with the edge model (lookup_set_add, the old prep
 * path) misses cameras near azimuth 160 and 20 that see the strip's outer points; the points table
 * lists the rod wherever one of its points faces the camera, and nowhere near the far side. */
static void test_points_rod_sees_normal_spread(void **st)
{
    (void)st;
    const double R = 0.02, az[3] = {60, 90, 120};
    lookup_point pts[6];
    for (int k = 0; k < 3; k++) {
        const double a = DEG2RAD(az[k]);
        for (int h = 0; h < 2; h++)
            pts[2 * k + h] = (lookup_point){R * sin(a), h ? 1.0 : 0.0, R * cos(a), sin(a), 0, cos(a)};
    }
    const lookup_patch rod = {.id = 0, .ymin = 0, .ymax = 1, .first = 0, .count = 6};
    const lookup_opts o = {.radius = 3, .r_in = 3, .r_out = 4.5, .nr = 4, .nth = 128, .normal_tol_deg = 1,
                           .has_cam_y = 1, .cam_y_lo = 0.5, .cam_y_hi = 0.5};
    lookup_set L = points_table(&rod, 1, pts, 1, &o, NULL);
    /* the edge model with the mean normal, as prep built it before */
    contour_patch cp = {.id = 0, .ymin = 0, .ymax = 1, .seg = {0, R, 0, -R}, .nx = 1, .nz = 0};
    contour_set c;
    make_contours(&cp, 1, &c);
    lookup_set M;
    lookup_set_init(&M, 1);
    const lookup_opts om = {.radius = 3, .r_in = 3, .r_out = 4.5, .nr = 4, .nth = 128};
    ldir_err e = {0};
    assert_int_equal(lookup_set_add(&M, &c, &om, &e), 0);
    long mean_missed = 0;
    for (int k = 0; k < 360; k++) {
        const double a = DEG2RAD(k + 0.5), r = 3.6, x = r * sin(a), z = r * cos(a);
        int sees = 0; /* some point of the rod faces the camera (at height 0.5) */
        for (int q = 0; q < 6; q++)
            sees |= pts[q].nx * (x - pts[q].x) + pts[q].nz * (z - pts[q].z) + pts[q].ny * (0.5 - pts[q].y) >= 0;
        if (sees) assert_true(listed_at(&L, 0.5, 0.5, x, z, 0));
        if (sees && !listed_at(&M, 0.5, 0.5, x, z, 0)) mean_missed++;
        /* the far side (facing away by more than 90 + 30 + cell size degrees) is not listed */
        const double off = fabs(fmod(k + 0.5 - 90 + 540, 360) - 180);
        if (off > 90 + 30 + 6) assert_false(listed_at(&L, 0.5, 0.5, x, z, 0));
    }
    assert_true(mean_missed > 20); /* the old cause: about 30 degrees either side */
    lookup_set_free(&L);
    lookup_set_free(&M);
    contour_free(&c);
}

/* Random patches of random oriented points, random cameras in the annulus, beyond its outer edge
 * (the query clamps to the outer ring) and at heights in the allowed range: a point facing the
 * camera (with its normal, or one within the tolerance of it) is always listed in its band. */
static void test_points_conservative_random(void **st)
{
    (void)st;
    enum { NP = 25, PER = 6 };
    uint32_t rs = 4242;
    lookup_point pts[NP * PER];
    lookup_patch p[NP];
    for (int i = 0; i < NP; i++) {
        p[i] = (lookup_patch){.id = (uint32_t)i, .first = (size_t)i * PER, .count = PER};
        double y0 = 2 * rng_unit(&rs), y1 = y0 + 0.5 * rng_unit(&rs);
        p[i].ymin = y0, p[i].ymax = y1;
        const double cx = -0.8 + 1.6 * rng_unit(&rs), cz = -0.8 + 1.6 * rng_unit(&rs);
        const double a0 = 2 * LDIR_PI * rng_unit(&rs); /* the patch faces about a0, +-40 degrees */
        for (int k = 0; k < PER; k++) {
            const double a = a0 + 1.4 * (rng_unit(&rs) - 0.5);
            const double el = (rng_unit(&rs) - 0.5) * (k == 0 ? 3.0 : 1.0); /* one nearly vertical */
            pts[i * PER + k] = (lookup_point){cx + 0.1 * rng_unit(&rs), y0 + (y1 - y0) * rng_unit(&rs),
                                              cz + 0.1 * rng_unit(&rs), cos(el) * sin(a), sin(el), cos(el) * cos(a)};
        }
    }
    const double tol = 8;
    const lookup_opts o = {.radius = 2.5, .r_in = 2.5, .r_out = 4, .nr = 3, .nth = 48, .normal_tol_deg = tol,
                           .has_cam_y = 1, .cam_y_lo = 0.2, .cam_y_hi = 1.8};
    lookup_build_stats bs;
    lookup_set L = points_table(p, NP, pts, NP, &o, &bs);
    long checked = 0, listed_n = 0, cells = 0;
    for (int it = 0; it < 4000; it++) {
        const double r = it % 5 == 0 ? 4 + 3 * rng_unit(&rs) : 2.5 + 1.5 * rng_unit(&rs);
        const double a = 2 * LDIR_PI * rng_unit(&rs), cy = 0.2 + 1.6 * rng_unit(&rs);
        const double x = r * sin(a), z = r * cos(a);
        for (int i = 0; i < NP; i++) {
            for (int k = 0; k < PER; k++) {
                const lookup_point *q = &pts[i * PER + k];
                /* the normal tilted by just under tol toward the camera */
                v3 n = v3_make(q->nx, q->ny, q->nz), w = v3_norm(v3_make(x - q->x, cy - q->y, z - q->z));
                v3 side = v3_sub(w, v3_scale(n, v3_dot(w, n)));
                const double sl = sqrt(v3_dot(side, side));
                v3 m = n;
                if (sl > 1e-9) {
                    const double t = DEG2RAD(tol) * 0.999;
                    m = v3_add(v3_scale(n, cos(t)), v3_scale(side, sin(t) / sl));
                }
                if (v3_dot(m, w) < 0) continue;
                checked++;
                if (!listed_at(&L, q->y, q->y, x, z, (uint32_t)i))
                    fail_msg("patch %d point %d (%.3f %.3f %.3f n %.3f %.3f %.3f) facing camera (%.3f, %.3f, %.3f) not listed; n.w %.4f",
                             i, k, q->x, q->y, q->z, q->nx, q->ny, q->nz, x, cy, z, v3_dot(n, w));
            }
            listed_n += listed_at(&L, 0, 3, x, z, (uint32_t)i);
            cells++;
        }
    }
    assert_true(checked > 1000);
    assert_true(bs.nband > 1);
    print_message("points table: %u bands, %u omni, mean list %.2f; listed %.0f%% of patch-camera pairs\n",
                  bs.nband, bs.nomni, bs.mean_list, 100.0 * listed_n / cells);
    assert_true(listed_n < 0.95 * cells); /* conservative, not everything */
    lookup_set_free(&L);
}

/* Band ends: a patch is served at both ends of its closed y-range, also where another patch
 * starts, and a flat patch (ymin = ymax, what contour_form skips as "flat") or one without normals
 * (count 0) is listed everywhere in its band. A camera inside r_in is flagged clamped. */
static void test_points_band_ends_flat_and_clamps(void **st)
{
    (void)st;
    lookup_point pts[3] = {
        {0, 0, 0.3, 0, 0, 1},    /* patch 0, y [0, 1], faces +Z */
        {0, 1, -0.3, 0, 0, -1},  /* patch 1, y [1, 2], faces -Z */
        {0.1, 0.5, 0, 0, 1, 0},  /* patch 2, flat at y 0.5, faces up: no top-view direction */
    };
    lookup_patch p[4] = {
        {.id = 0, .ymin = 0, .ymax = 1, .first = 0, .count = 1},
        {.id = 1, .ymin = 1, .ymax = 2, .first = 1, .count = 1},
        {.id = 2, .ymin = 0.5, .ymax = 0.5, .first = 2, .count = 1},
        {.id = 3, .ymin = 1.5, .ymax = 1.7, .first = 0, .count = 0}, /* no normals at all */
    };
    const lookup_opts o = {.radius = 2, .r_in = 2, .r_out = 4, .nr = 2, .nth = 32, .has_cam_y = 1,
                           .cam_y_lo = 0, .cam_y_hi = 2};
    lookup_build_stats bs;
    lookup_set L = points_table(p, 4, pts, 4, &o, &bs);
    assert_int_equal(bs.nomni, 1);
    /* in front (+Z) at y = 1 exactly: patch 0's top; behind at y = 1: patch 1's bottom */
    assert_true(listed_at(&L, 1, 1, 0, 3, 0));
    assert_true(listed_at(&L, 0, 0, 0, 3, 0));
    assert_true(listed_at(&L, 1, 1, 0, -3, 1));
    assert_true(listed_at(&L, 2, 2, 0, -3, 1));
    assert_false(listed_at(&L, 0.5, 0.5, 0, -3, 0)); /* patch 0 from behind */
    assert_false(listed_at(&L, 1.5, 1.5, 0, 3, 1));
    /* the flat patch and the one without normals: from every side */
    for (int k = 0; k < 8; k++) {
        const double a = k * LDIR_PI / 4;
        assert_true(listed_at(&L, 0.5, 0.5, 3 * sin(a), 3 * cos(a), 2));
        assert_true(listed_at(&L, 1.6, 1.6, 3 * sin(a), 3 * cos(a), 3));
    }
    /* beyond r_out: clamped to the outer ring, which reaches to infinity */
    lookup_result q;
    lookup_query_xz(&L, 0.5, 0.5, 0, 50, &q);
    assert_true(q.flags & LOOKUP_F_R_CLAMPED);
    assert_true(listed_at(&L, 0.5, 0.5, 0, 50, 0));
    lookup_query_xz(&L, 0.5, 0.5, 0, 1, &q);
    assert_true(q.flags & LOOKUP_F_R_CLAMPED);
    /* bad input */
    lookup_set B;
    lookup_set_init(&B, 4);
    ldir_err e = {0};
    lookup_patch bad = p[0];
    bad.ymax = 0.5; /* point y 0 is inside, but pts[0] for patch 3 ... use the y check on patch 1 */
    lookup_patch bad2 = {.id = 1, .ymin = 1.2, .ymax = 2, .first = 1, .count = 1};
    assert_int_equal(lookup_set_add_points(&B, &bad2, 1, pts, &o, NULL, &e), LDIR_EUSAGE);
    assert_non_null(strstr(e.msg, "outside"));
    bad.id = 9;
    assert_int_equal(lookup_set_add_points(&B, &bad, 1, pts, &o, NULL, &e), LDIR_EUSAGE);
    assert_non_null(strstr(e.msg, "out of range"));
    lookup_opts ob = o;
    ob.normal_tol_deg = 95;
    assert_int_equal(lookup_set_add_points(&B, p, 1, pts, &ob, NULL, &e), LDIR_EUSAGE);
    assert_non_null(strstr(e.msg, "tolerance"));
    lookup_set_free(&B);
    lookup_set_free(&L);
}

/* Version 2 (the default layout): lists as references to an earlier list plus a difference, cells
 * as varint deltas. It round-trips exactly, is much smaller than version 1 on a table of many
 * similar lists, and its own checks name what is wrong. */
static void test_v2_compact_and_checked(void **st)
{
    (void)st;
    enum { NP = 60, PER = 4 };
    uint32_t rs = 7;
    lookup_point pts[NP * PER];
    lookup_patch p[NP];
    for (int i = 0; i < NP; i++) {
        p[i] = (lookup_patch){.id = (uint32_t)i, .ymin = 0.02 * i, .ymax = 0.02 * i + 0.3,
                              .first = (size_t)i * PER, .count = PER};
        const double a0 = 2 * LDIR_PI * rng_unit(&rs);
        for (int k = 0; k < PER; k++) {
            const double a = a0 + 0.2 * k;
            pts[i * PER + k] = (lookup_point){0.3 * sin(a), p[i].ymin + 0.09 * k, 0.3 * cos(a), sin(a), 0, cos(a)};
        }
    }
    const lookup_opts o = {.radius = 2, .r_in = 2, .r_out = 4, .nr = 3, .nth = 64};
    lookup_set L = points_table(p, NP, pts, NP, &o, NULL);
    uint8_t *b1, *b2;
    size_t n1, n2;
    ldir_err e = {0};
    assert_int_equal(lookup_encode_version(&L, 1, &b1, &n1, &e), 0);
    assert_int_equal(lookup_encode(&L, &b2, &n2, &e), 0);
    lookup_set R1, R2;
    assert_int_equal(lookup_decode(b1, n1, "v1.lut", NP, &R1, &e), 0);
    assert_int_equal(lookup_decode(b2, n2, "v2.lut", NP, &R2, &e), 0);
    assert_sets_equal(&L, &R1);
    assert_sets_equal(&L, &R2);
    print_message("lookup file: version 1 %zu bytes, version 2 %zu bytes\n", n1, n2);
    assert_true(n2 * 3 < n1);
    /* corrupt version 2: every block offset of circle 0 (record at 32: bands +48, cells +56,
     * lists +64, end +72) */
    const uint64_t oc = le_get_u64(b2 + 32 + 56), ol = le_get_u64(b2 + 32 + 64), oe = le_get_u64(b2 + 32 + 72);
    expect_bad_n(b2, n2, 32 + 72, (const uint8_t *)"\xff\xff\xff\xff\x00\x00\x00\x00", 8, "outside the file", NP);
    expect_bad_n(b2, n2, 32 + 56, b2 + 32 + 64, 8, "outside the file", NP); /* no room for the cells */
    /* the first cell's delta: -1 (zigzag 1), before list 0 */
    const uint8_t minus1 = 1;
    expect_bad_n(b2, n2, (size_t)oc, &minus1, 1, "list out of range", NP);
    uint8_t *b = malloc(n2 + 8);
    lookup_set R;
    /* the first list referring to a list before it (there is none) */
    memcpy(b, b2, n2);
    b[ol] = 1;
    assert_int_equal(lookup_decode(b, n2, "bad.lut", NP, &R, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "reference"));
    /* a patch id beyond npatch in the last list: set the first diff delta of list 0 to 127 */
    memcpy(b, b2, n2);
    assert_true(b[ol] == 0 && b[ol + 1] > 0); /* list 0: no reference, some ids */
    b[ol + 2] = 0x7f;
    assert_int_equal(lookup_decode(b, n2, "bad.lut", NP, &R, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "out of range"));
    /* the declared id count, too small and absurdly large */
    memcpy(b, b2, n2);
    const uint64_t nids = le_get_u64(b2 + 32 + 40);
    for (int k = 0; k < 8; k++) b[32 + 40 + k] = (uint8_t)((nids - 1) >> (8 * k));
    assert_int_equal(lookup_decode(b, n2, "bad.lut", NP, &R, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "declared"));
    for (int k = 0; k < 8; k++) b[32 + 40 + k] = (uint8_t)(((uint64_t)1 << 31) >> (8 * k));
    assert_int_equal(lookup_decode(b, n2, "bad.lut", NP, &R, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "lists can hold"));
    /* truncated inside the lists */
    memcpy(b, b2, n2);
    for (int k = 0; k < 8; k++) b[24 + k] = (uint8_t)((uint64_t)(oe - 1) >> (8 * k));
    assert_int_equal(lookup_decode(b, (size_t)(oe - 1), "bad.lut", NP, &R, &e), LDIR_EFORMAT);
    free(b);
    ldir_free(b1);
    ldir_free(b2);
    lookup_set_free(&R1);
    lookup_set_free(&R2);
    lookup_set_free(&L);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wall_facing_plus_z),
        cmocka_unit_test(test_sector_exact_cases),
        cmocka_unit_test(test_conservative_and_exact),
        cmocka_unit_test(test_dedupe_shares_lists),
        cmocka_unit_test(test_lookup_cost_independent_of_patch_count),
        cmocka_unit_test(test_circles_and_clamping),
        cmocka_unit_test(test_file_round_trip),
        cmocka_unit_test(test_corrupt_files),
        cmocka_unit_test(test_fuzz_mutations),
        cmocka_unit_test(test_alloc_failures),
        cmocka_unit_test(test_ring_interval_exact),
        cmocka_unit_test(test_points_rod_sees_normal_spread),
        cmocka_unit_test(test_points_conservative_random),
        cmocka_unit_test(test_points_band_ends_flat_and_clamps),
        cmocka_unit_test(test_v2_compact_and_checked),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
