/* lookup_table.c: the patch lookup table's query and its file codec (lookup_table.h has the
 * format and the contract). Bytes are encoded one by one (core/le.h), so the file is the same on
 * every host; the reader checks every size and offset against the file before it allocates or
 * follows one. */
#include "data/lookup_table.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/le.h"
#include "core/vmath.h"

#define LOOKUP_TWO_PI (2.0 * LDIR_PI)
#define LOOKUP_HEADER_SIZE 32u
#define LOOKUP_RECORD_SIZE 88u

void lookup_table_free(lookup_table *t)
{
    ldir_free(t->band_y);
    ldir_free(t->cell);
    ldir_free(t->list_off);
    ldir_free(t->ids);
    memset(t, 0, sizeof *t);
}

void lookup_set_init(lookup_set *L, uint32_t npatch)
{
    memset(L, 0, sizeof *L);
    L->npatch = npatch;
}

void lookup_set_free(lookup_set *L)
{
    for (uint32_t c = 0; c < L->ncircle; c++) lookup_table_free(&L->circles[c]);
    ldir_free(L->circles);
    memset(L, 0, sizeof *L);
}

/* ------------------------------------------------------------------------------------------ */
/* Runtime lookup: a binary search over circles and over bands (neither depends on the patch
 * count), then two multiplications for the cell. */

void lookup_query(const lookup_set *L, double y_lo, double y_hi, double r, double az_rad,
                  lookup_result *q)
{
    memset(q, 0, sizeof *q);
    if (L->ncircle == 0) return;
    long ops = 0;
    if (!isfinite(r)) r = 0;
    uint32_t lo = 0, hi = L->ncircle; /* largest radius <= r: first index with radius > r, minus 1 */
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        ops++;
        if (L->circles[mid].radius <= r) lo = mid + 1; else hi = mid;
    }
    int flags = 0;
    if (lo == 0) { flags = LOOKUP_F_CIRCLE_CLAMPED; lo = 1; }
    lookup_query_in(L, lo - 1, y_lo, y_hi, r, az_rad, q);
    q->flags |= flags;
    q->ops += ops;
}

void lookup_query_in(const lookup_set *L, uint32_t circle, double y_lo, double y_hi, double r, double az_rad,
                     lookup_result *q)
{
    LDIR_ASSERT(circle < L->ncircle);
    memset(q, 0, sizeof *q);
    long ops = 0;
    if (!isfinite(r)) r = 0;
    q->circle = circle;
    const lookup_table *t = &L->circles[q->circle];

    if (r < t->r_in) { r = t->r_in; q->flags |= LOOKUP_F_R_CLAMPED; }
    if (r > t->r_out) { r = t->r_out; q->flags |= LOOKUP_F_R_CLAMPED; }
    double fi = (r - t->r_in) / (t->r_out - t->r_in) * t->nr;
    q->ir = fi >= t->nr ? t->nr - 1 : (uint32_t)fi;
    const double a = isfinite(az_rad) ? ang_wrap(az_rad, LOOKUP_TWO_PI) : 0.0;
    double fj = a / LOOKUP_TWO_PI * t->nth;
    q->ith = fj >= t->nth ? t->nth - 1 : (uint32_t)fj;
    ops += 2;

    if (y_lo > y_hi) { double s = y_lo; y_lo = y_hi; y_hi = s; }
    if (isnan(y_lo) || isnan(y_hi)) { q->band0 = q->band1 = 0; q->ops = ops; return; }
    /* band0 = first band with y1 > y_lo; band1 = first band with y0 > y_hi */
    uint32_t b_lo = 0, b_hi = t->nband;
    while (b_lo < b_hi) {
        uint32_t mid = b_lo + (b_hi - b_lo) / 2;
        ops++;
        if (t->band_y[2 * mid + 1] > y_lo) b_hi = mid; else b_lo = mid + 1;
    }
    q->band0 = b_lo;
    b_hi = t->nband;
    while (b_lo < b_hi) {
        uint32_t mid = b_lo + (b_hi - b_lo) / 2;
        ops++;
        if (t->band_y[2 * mid] > y_hi) b_hi = mid; else b_lo = mid + 1;
    }
    q->band1 = b_lo;
    q->ops = ops;
}

void lookup_query_xz(const lookup_set *L, double y_lo, double y_hi, double x, double z,
                     lookup_result *q)
{
    lookup_query(L, y_lo, y_hi, hypot(x, z), atan2(x, z), q);
}

const uint32_t *lookup_list(const lookup_set *L, const lookup_result *q, uint32_t b, uint32_t *count)
{
    LDIR_ASSERT(q->circle < L->ncircle);
    const lookup_table *t = &L->circles[q->circle];
    LDIR_ASSERT(b >= q->band0 && b < q->band1 && b < t->nband && q->ir < t->nr && q->ith < t->nth);
    uint32_t li = t->cell[((size_t)b * t->nr + q->ir) * t->nth + q->ith];
    *count = t->list_off[li + 1] - t->list_off[li];
    return t->ids + t->list_off[li];
}

/* ------------------------------------------------------------------------------------------ */
/* File format (lookup_table.h): byte-wise little-endian (core/le.h), independent of the host. */

static int lookup_encode_v1(const lookup_set *L, uint8_t **buf, size_t *len, ldir_err *e)
{
    *buf = NULL;
    *len = 0;
    uint64_t total = LOOKUP_HEADER_SIZE + (uint64_t)L->ncircle * LOOKUP_RECORD_SIZE;
    for (uint32_t c = 0; c < L->ncircle; c++) {
        const lookup_table *t = &L->circles[c];
        total += 16ull * t->nband + 4ull * t->nband * t->nr * t->nth + 4ull * (t->nlist + 1ull) +
                 4ull * t->list_off[t->nlist];
    }
    if (total > LDIR_ALLOC_MAX) return err_set(e, LDIR_ENOMEM, NULL, 0, "lookup table too large to write");
    uint8_t *p = ldir_calloc(1, (size_t)total);
    if (!p) return err_set(e, LDIR_ENOMEM, NULL, 0, "lookup table: out of memory");
    memcpy(p, LOOKUP_MAGIC, 8); /* the literal's NUL is the eighth byte */
    le_put_u32(p + 8, 1);
    le_put_u32(p + 12, L->npatch);
    le_put_u32(p + 16, L->ncircle);
    le_put_u32(p + 20, 0);
    le_put_u64(p + 24, total);
    uint64_t off = LOOKUP_HEADER_SIZE + (uint64_t)L->ncircle * LOOKUP_RECORD_SIZE;
    for (uint32_t c = 0; c < L->ncircle; c++) {
        const lookup_table *t = &L->circles[c];
        uint8_t *r = p + LOOKUP_HEADER_SIZE + (size_t)c * LOOKUP_RECORD_SIZE;
        size_t ncell = (size_t)t->nband * t->nr * t->nth, nids = t->list_off[t->nlist];
        le_put_f64(r + 0, t->radius);
        le_put_f64(r + 8, t->r_in);
        le_put_f64(r + 16, t->r_out);
        le_put_u32(r + 24, t->nband);
        le_put_u32(r + 28, t->nr);
        le_put_u32(r + 32, t->nth);
        le_put_u32(r + 36, t->nlist);
        le_put_u64(r + 40, nids);
        le_put_u64(r + 48, off);
        for (size_t b = 0; b < 2 * (size_t)t->nband; b++, off += 8) le_put_f64(p + off, t->band_y[b]);
        le_put_u64(r + 56, off);
        for (size_t k = 0; k < ncell; k++, off += 4) le_put_u32(p + off, t->cell[k]);
        le_put_u64(r + 64, off);
        for (size_t k = 0; k <= t->nlist; k++, off += 4) le_put_u32(p + off, t->list_off[k]);
        le_put_u64(r + 72, off);
        for (size_t k = 0; k < nids; k++, off += 4) le_put_u32(p + off, t->ids[k]);
        le_put_u64(r + 80, 0);
    }
    LDIR_ASSERT(off == total);
    *buf = p;
    *len = (size_t)total;
    return 0;
}

/* Version 2 (lookup_table.h): a growable byte buffer, varints (LEB128) and the list references. */
typedef struct lookup_out {
    uint8_t *p;
    size_t n, cap;
    int bad;
} lookup_out;

static uint8_t *lookup_out_reserve(lookup_out *o, size_t k)
{
    if (o->bad) return NULL;
    if (ldir_grow((void **)&o->p, &o->cap, o->n + k, 1, 4096)) {
        o->bad = 1;
        return NULL;
    }
    uint8_t *r = o->p + o->n;
    o->n += k;
    return r;
}

static void lookup_out_varint(lookup_out *o, uint64_t v)
{
    uint8_t tmp[10];
    size_t k = 0;
    do {
        tmp[k++] = (uint8_t)((v & 0x7f) | (v >= 0x80 ? 0x80 : 0));
        v >>= 7;
    } while (v);
    uint8_t *q = lookup_out_reserve(o, k);
    if (q) memcpy(q, tmp, k);
}

static size_t lookup_varint_size(uint64_t v)
{
    size_t k = 1;
    while (v >= 0x80) { v >>= 7; k++; }
    return k;
}

/* Symmetric difference of two ascending lists into out (may be NULL); returns its length and adds
 * the bytes of its delta varints to *bytes. */
static size_t lookup_symdiff(const uint32_t *a, size_t na, const uint32_t *b, size_t nb, uint32_t *out,
                             size_t *bytes)
{
    size_t i = 0, j = 0, n = 0;
    int64_t prev = -1;
    while (i < na || j < nb) {
        uint32_t v;
        if (j == nb || (i < na && a[i] < b[j])) v = a[i++];
        else if (i == na || b[j] < a[i]) v = b[j++];
        else { i++; j++; continue; }
        if (out) out[n] = v;
        n++;
        *bytes += lookup_varint_size((uint64_t)((int64_t)v - prev - 1));
        prev = v;
    }
    return n;
}

static void lookup_out_list(lookup_out *o, const lookup_table *t, uint32_t li, uint32_t *tmp)
{
    const uint32_t *ids = t->ids + t->list_off[li];
    const size_t n = t->list_off[li + 1] - t->list_off[li];
    size_t best_bytes = 0, back = 0;
    (void)lookup_symdiff(ids, n, NULL, 0, NULL, &best_bytes);
    best_bytes += lookup_varint_size(n);
    for (uint32_t k = 1; k <= LOOKUP_REF_WINDOW && k <= li; k++) {
        const uint32_t r = li - k;
        size_t bytes = lookup_varint_size(k);
        const size_t nd = lookup_symdiff(ids, n, t->ids + t->list_off[r], t->list_off[r + 1] - t->list_off[r],
                                         NULL, &bytes);
        bytes += lookup_varint_size(nd);
        if (bytes < best_bytes) { best_bytes = bytes; back = k; }
    }
    size_t dummy = 0, nd;
    if (back) {
        const uint32_t r = li - (uint32_t)back;
        nd = lookup_symdiff(ids, n, t->ids + t->list_off[r], t->list_off[r + 1] - t->list_off[r], tmp, &dummy);
    } else {
        nd = lookup_symdiff(ids, n, NULL, 0, tmp, &dummy);
    }
    lookup_out_varint(o, back);
    lookup_out_varint(o, nd);
    int64_t prev = -1;
    for (size_t k = 0; k < nd; k++) {
        lookup_out_varint(o, (uint64_t)((int64_t)tmp[k] - prev - 1));
        prev = tmp[k];
    }
}

int lookup_encode(const lookup_set *L, uint8_t **buf, size_t *len, ldir_err *e)
{
    return lookup_encode_version(L, LOOKUP_VERSION, buf, len, e);
}

int lookup_encode_version(const lookup_set *L, uint32_t version, uint8_t **buf, size_t *len, ldir_err *e)
{
    if (version == 1) return lookup_encode_v1(L, buf, len, e);
    LDIR_ASSERT(version == 2);
    *buf = NULL;
    *len = 0;
    lookup_out o = {0};
    /* scratch for one list's symmetric difference with a recent list: at most the two lists'
     * lengths together (sized by the lists, not by npatch, which a file may declare huge) */
    size_t maxlen = 0;
    for (uint32_t c = 0; c < L->ncircle; c++)
        for (uint32_t li = 0; li < L->circles[c].nlist; li++) {
            const size_t n = L->circles[c].list_off[li + 1] - L->circles[c].list_off[li];
            if (n > maxlen) maxlen = n;
        }
    uint32_t *tmp = ldir_malloc((2 * maxlen + 1) * sizeof *tmp);
    const size_t head = LOOKUP_HEADER_SIZE + (size_t)L->ncircle * LOOKUP_RECORD_SIZE;
    uint8_t *h = lookup_out_reserve(&o, head);
    if (h) memset(h, 0, head);
    for (uint32_t c = 0; c < L->ncircle && tmp && !o.bad; c++) {
        const lookup_table *t = &L->circles[c];
        const size_t ncell = (size_t)t->nband * t->nr * t->nth;
        uint64_t offs[4];
        offs[0] = o.n;
        for (size_t b = 0; b < 2 * (size_t)t->nband; b++) {
            uint8_t *q = lookup_out_reserve(&o, 8);
            if (q) le_put_f64(q, t->band_y[b]);
        }
        offs[1] = o.n;
        int64_t prev = 0; /* cells: zigzag deltas of the list index, neighbours share lists */
        for (size_t k = 0; k < ncell; k++) {
            const int64_t d = (int64_t)t->cell[k] - prev;
            lookup_out_varint(&o, d >= 0 ? (uint64_t)d << 1 : ((uint64_t)(-d) << 1) - 1);
            prev = t->cell[k];
        }
        offs[2] = o.n;
        for (uint32_t li = 0; li < t->nlist; li++) lookup_out_list(&o, t, li, tmp);
        offs[3] = o.n;
        if (o.bad) break;
        uint8_t *r = o.p + LOOKUP_HEADER_SIZE + (size_t)c * LOOKUP_RECORD_SIZE;
        le_put_f64(r + 0, t->radius);
        le_put_f64(r + 8, t->r_in);
        le_put_f64(r + 16, t->r_out);
        le_put_u32(r + 24, t->nband);
        le_put_u32(r + 28, t->nr);
        le_put_u32(r + 32, t->nth);
        le_put_u32(r + 36, t->nlist);
        le_put_u64(r + 40, t->list_off[t->nlist]);
        for (int k = 0; k < 4; k++) le_put_u64(r + 48 + 8 * k, offs[k]);
        le_put_u64(r + 80, 0);
    }
    ldir_free(tmp);
    if (!tmp || o.bad) {
        ldir_free(o.p);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "lookup table: out of memory");
    }
    memcpy(o.p, LOOKUP_MAGIC, 8);
    le_put_u32(o.p + 8, 2);
    le_put_u32(o.p + 12, L->npatch);
    le_put_u32(o.p + 16, L->ncircle);
    le_put_u32(o.p + 20, 0);
    le_put_u64(o.p + 24, o.n);
    *buf = o.p;
    *len = o.n;
    return 0;
}

int lookup_write(const lookup_set *L, const char *path, ldir_err *e)
{
    uint8_t *buf;
    size_t len;
    if (lookup_encode(L, &buf, &len, e)) return e ? e->code : LDIR_ENOMEM;
    int rc = fs_write_atomic(path, buf, len, e);
    ldir_free(buf);
    return rc;
}

/* A block of count * elem bytes at off lies in [data_start, len)? Overflow-safe. */
static int lookup_block_ok(uint64_t off, uint64_t count, uint64_t elem, uint64_t data_start,
                           uint64_t len)
{
    if (count > len || elem > len || (count && elem > len / count)) return 0;
    uint64_t size = count * elem;
    return off >= data_start && off <= len && size <= len - off;
}

/* A varint at *pos, before end; 0 on success. Longer than 10 bytes or past end: -1. */
static int lookup_get_varint(const uint8_t *buf, uint64_t *pos, uint64_t end, uint64_t *v)
{
    uint64_t x = 0;
    for (int k = 0; k < 10; k++) {
        if (*pos >= end) return -1;
        const uint8_t b = buf[(*pos)++];
        if (k == 9 && b > 1) return -1; /* more than 64 bits */
        x |= (uint64_t)(b & 0x7f) << (7 * k);
        if (!(b & 0x80)) { *v = x; return 0; }
    }
    return -1;
}

/* Version 2 blocks of circle c (lookup_table.h): checked against the file before anything is allocated,
 * then decoded with every value checked. */
/* The band y-ranges of one circle (both file versions store them alike: nband pairs of f64 at p),
 * each non-empty and in order. The caller has checked that the bytes are in the file. */
static int lookup_decode_bands(const uint8_t *p, lookup_table *t, uint32_t c, const char *name,
                               ldir_err *e)
{
    for (uint32_t b = 0; b < t->nband; b++) {
        double y0 = le_get_f64(p + 16ull * b), y1 = le_get_f64(p + 16ull * b + 8);
        if (!(isfinite(y0) && isfinite(y1) && y0 < y1) || (b > 0 && !(t->band_y[2 * b - 1] <= y0)))
            return err_set(e, LDIR_EFORMAT, name, 0,
                           "circle %u, band %u: y-range [%g, %g) empty or out of order", c, b, y0, y1);
        t->band_y[2 * b] = y0;
        t->band_y[2 * b + 1] = y1;
    }
    return 0;
}

static int lookup_decode_v2(const uint8_t *buf, size_t len, const char *name, uint32_t c,
                            uint64_t data_start, uint32_t npatch, uint32_t nlist, uint64_t nids,
                            uint64_t ob, uint64_t oc, uint64_t ol, uint64_t oe, lookup_table *t,
                            ldir_err *e)
{
    const uint64_t ncell = (uint64_t)t->nband * t->nr * t->nth;
    /* each cell takes at least one byte, each list two; a list holds at most npatch ids and the
     * references cannot make the ids more than LOOKUP_MAX_EXPANSION times the file's bytes */
    if (!lookup_block_ok(ob, 2ull * t->nband, 8, data_start, len) || oc != ob + 16ull * t->nband ||
        ol < oc || oe < ol || oe > len || ol - oc < ncell || (oe - ol) / 2 < nlist)
        return err_set(e, LDIR_EFORMAT, name, 0, "circle %u: a block's offset or size is outside the file", c);
    if (nids > UINT32_MAX || nids > (uint64_t)nlist * npatch || nids / LOOKUP_MAX_EXPANSION > len)
        return err_set(e, LDIR_EFORMAT, name, 0, "circle %u: %llu patch ids is more than %u lists can hold", c,
                       (unsigned long long)nids, nlist);
    t->band_y = ldir_calloc(2ull * t->nband + 1, sizeof *t->band_y);
    t->cell = ldir_calloc((size_t)ncell + 1, sizeof *t->cell);
    t->list_off = ldir_calloc((size_t)nlist + 1, sizeof *t->list_off);
    t->ids = ldir_calloc((size_t)nids + 1, sizeof *t->ids);
    uint32_t *diff = ldir_calloc((size_t)(oe - ol) + 1, sizeof *diff); /* a diff id takes a byte */
    int rc = 0;
    if (!t->band_y || !t->cell || !t->list_off || !t->ids || !diff) {
        rc = err_set(e, LDIR_ENOMEM, name, 0, "out of memory");
        goto done;
    }
    t->nlist = nlist;
    if ((rc = lookup_decode_bands(buf + ob, t, c, name, e))) goto done;
    uint64_t pos = oc, v;
    int64_t prev = 0;
    for (uint64_t k = 0; k < ncell; k++) {
        if (lookup_get_varint(buf, &pos, ol, &v)) {
            rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u, cell %llu: truncated", c, (unsigned long long)k);
            goto done;
        }
        const int64_t d = v & 1 ? -(int64_t)((v >> 1) + 1) : (int64_t)(v >> 1);
        if (v >> 62 || prev + d < 0 || prev + d >= (int64_t)nlist) {
            rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u, cell %llu: list out of range (%u lists)", c,
                         (unsigned long long)k, nlist);
            goto done;
        }
        prev += d;
        t->cell[k] = (uint32_t)prev;
    }
    if (pos != ol) {
        rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u: cell block has trailing bytes", c);
        goto done;
    }
    uint64_t cur = 0;
    for (uint32_t li = 0; li < nlist; li++) {
        uint64_t back, nd;
        if (lookup_get_varint(buf, &pos, oe, &back) || lookup_get_varint(buf, &pos, oe, &nd)) {
            rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u, list %u: truncated", c, li);
            goto done;
        }
        if (back > li || nd > oe - pos) {
            rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u, list %u: reference or length out of range", c, li);
            goto done;
        }
        uint64_t id = 0;
        for (uint64_t k = 0; k < nd; k++) {
            if (lookup_get_varint(buf, &pos, oe, &v) || v >= npatch ||
                (id = (k ? id + 1 : 0) + v) >= npatch) {
                rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u, list %u: patch id out of range (%u patches)",
                             c, li, npatch);
                goto done;
            }
            diff[k] = (uint32_t)id;
        }
        const uint32_t *ref = back ? t->ids + t->list_off[li - back] : NULL;
        const size_t nref = back ? t->list_off[li - back + 1] - t->list_off[li - back] : 0;
        size_t i = 0, j = 0;
        while (i < nref || j < nd) { /* the list is ref XOR diff, ascending by the merge */
            uint32_t x;
            if (j == nd || (i < nref && ref[i] < diff[j])) x = ref[i++];
            else if (i == nref || diff[j] < ref[i]) x = diff[j++];
            else { i++; j++; continue; }
            if (cur >= nids) {
                rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u, list %u: more patch ids than the %llu declared",
                             c, li, (unsigned long long)nids);
                goto done;
            }
            t->ids[cur++] = x;
        }
        t->list_off[li + 1] = (uint32_t)cur;
    }
    if (cur != nids || pos != oe)
        rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u: lists hold %llu ids, %llu declared%s", c,
                     (unsigned long long)cur, (unsigned long long)nids, pos != oe ? ", trailing bytes" : "");
done:
    ldir_free(diff);
    return rc;
}

int lookup_decode(const uint8_t *buf, size_t len, const char *name, uint32_t npatch_known,
                  lookup_set *L, ldir_err *e)
{
    memset(L, 0, sizeof *L);
    if (len < LOOKUP_HEADER_SIZE)
        return err_set(e, LDIR_EFORMAT, name, 0, "truncated header (%zu bytes, need %u)", len, LOOKUP_HEADER_SIZE);
    if (memcmp(buf, LOOKUP_MAGIC, 8))
        return err_set(e, LDIR_EFORMAT, name, 0, "not a patch lookup table (bad magic)");
    uint32_t ver = le_get_u32(buf + 8);
    if (ver != 1 && ver != LOOKUP_VERSION)
        return err_set(e, LDIR_EFORMAT, name, 0, "unsupported version %u (expected 1 or %u)", ver, LOOKUP_VERSION);
    uint32_t npatch = le_get_u32(buf + 12), ncircle = le_get_u32(buf + 16);
    uint64_t fsize = le_get_u64(buf + 24);
    if (fsize != len)
        return err_set(e, LDIR_EFORMAT, name, 0, "header says %llu bytes but the file has %zu (truncated?)",
                       (unsigned long long)fsize, len);
    if (le_get_u32(buf + 20) != 0) return err_set(e, LDIR_EFORMAT, name, 0, "reserved header field is not 0");
    if (npatch_known && npatch != npatch_known)
        return err_set(e, LDIR_EFORMAT, name, 0, "made for %u patches, the dataset has %u", npatch, npatch_known);
    if (ncircle < 1 || ncircle > LOOKUP_MAX_CIRCLES)
        return err_set(e, LDIR_EFORMAT, name, 0, "%u sampling circles (1 to %u allowed)", ncircle, LOOKUP_MAX_CIRCLES);
    uint64_t data_start = LOOKUP_HEADER_SIZE + (uint64_t)ncircle * LOOKUP_RECORD_SIZE;
    if (data_start > len)
        return err_set(e, LDIR_EFORMAT, name, 0, "truncated: %u circle records need %llu bytes, file has %zu",
                       ncircle, (unsigned long long)data_start, len);

    lookup_set S = {0};
    S.npatch = npatch;
    S.circles = ldir_calloc(ncircle, sizeof *S.circles);
    if (!S.circles) return err_set(e, LDIR_ENOMEM, name, 0, "out of memory");
    int rc = 0;
    for (uint32_t c = 0; c < ncircle; c++) {
        const uint8_t *r = buf + LOOKUP_HEADER_SIZE + (size_t)c * LOOKUP_RECORD_SIZE;
        lookup_table *t = &S.circles[c];
        S.ncircle = c + 1; /* so cleanup frees what this circle allocates */
        t->radius = le_get_f64(r);
        t->r_in = le_get_f64(r + 8);
        t->r_out = le_get_f64(r + 16);
        t->nband = le_get_u32(r + 24);
        t->nr = le_get_u32(r + 28);
        t->nth = le_get_u32(r + 32);
        uint32_t nlist = le_get_u32(r + 36);
        uint64_t nids = le_get_u64(r + 40);
        uint64_t ob = le_get_u64(r + 48), oc = le_get_u64(r + 56), ol = le_get_u64(r + 64),
                 oi = le_get_u64(r + 72);
        if (!(isfinite(t->radius) && t->radius > 0 && isfinite(t->r_in) && isfinite(t->r_out) &&
              t->r_in >= 0 && t->r_in < t->r_out)) {
            rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u: bad radius or annulus (%g; %g to %g)", c,
                         t->radius, t->r_in, t->r_out);
            goto fail;
        }
        if (c > 0 && !(t->radius > S.circles[c - 1].radius)) {
            rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u: radius %g not above the previous circle's", c, t->radius);
            goto fail;
        }
        if (t->nr < 1 || t->nth < 1 || (uint64_t)t->nr * t->nth > LOOKUP_MAX_CELLS_PER_BAND) {
            rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u: %u x %u cells per band (1 to %u allowed)", c,
                         t->nr, t->nth, LOOKUP_MAX_CELLS_PER_BAND);
            goto fail;
        }
        if (le_get_u64(r + 80) != 0) {
            rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u: reserved field is not 0", c);
            goto fail;
        }
        uint64_t ncell = (uint64_t)t->nband * t->nr * t->nth; /* < 2^32 * 2^22: no overflow */
        if (ver == 2) {
            if ((rc = lookup_decode_v2(buf, len, name, c, data_start, npatch, nlist, nids, ob, oc, ol, oi, t, e)))
                goto fail;
            continue;
        }
        if (nids > UINT32_MAX || !lookup_block_ok(ob, 2ull * t->nband, 8, data_start, len) ||
            !lookup_block_ok(oc, ncell, 4, data_start, len) ||
            !lookup_block_ok(ol, (uint64_t)nlist + 1, 4, data_start, len) ||
            !lookup_block_ok(oi, nids, 4, data_start, len)) {
            rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u: a block's offset or size is outside the file", c);
            goto fail;
        }
        /* Every block fits in the file, so these sizes are bounded by len. */
        t->band_y = ldir_calloc(2ull * t->nband + 1, sizeof *t->band_y);
        t->cell = ldir_calloc((size_t)ncell + 1, sizeof *t->cell);
        t->list_off = ldir_calloc((size_t)nlist + 1, sizeof *t->list_off);
        t->ids = ldir_calloc((size_t)nids + 1, sizeof *t->ids);
        if (!t->band_y || !t->cell || !t->list_off || !t->ids) {
            rc = err_set(e, LDIR_ENOMEM, name, 0, "out of memory");
            goto fail;
        }
        t->nlist = nlist;
        if ((rc = lookup_decode_bands(buf + ob, t, c, name, e))) goto fail;
        for (uint64_t k = 0; k < ncell; k++) {
            t->cell[k] = le_get_u32(buf + oc + 4 * k);
            if (t->cell[k] >= nlist) {
                rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u, cell %llu: list %u out of range (%u lists)", c,
                             (unsigned long long)k, t->cell[k], nlist);
                goto fail;
            }
        }
        for (uint64_t k = 0; k <= nlist; k++) {
            t->list_off[k] = le_get_u32(buf + ol + 4 * k);
            if ((k == 0 && t->list_off[k] != 0) || (k > 0 && t->list_off[k] < t->list_off[k - 1]) ||
                t->list_off[k] > nids || (k == nlist && t->list_off[k] != nids)) {
                rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u: list offset %llu is %u, out of order or range",
                             c, (unsigned long long)k, t->list_off[k]);
                goto fail;
            }
        }
        for (uint32_t li = 0; li < nlist; li++)
            for (uint32_t k = t->list_off[li]; k < t->list_off[li + 1]; k++) {
                t->ids[k] = le_get_u32(buf + oi + 4ull * k);
                if (t->ids[k] >= npatch) {
                    rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u, list %u: patch id %u out of range (%u patches)",
                                 c, li, t->ids[k], npatch);
                    goto fail;
                }
                if (k > t->list_off[li] && t->ids[k] <= t->ids[k - 1]) {
                    rc = err_set(e, LDIR_EFORMAT, name, 0, "circle %u, list %u: patch ids not ascending", c, li);
                    goto fail;
                }
            }
    }
    *L = S;
    return 0;
fail:
    lookup_set_free(&S);
    return rc;
}

int lookup_read(const char *path, uint32_t npatch_known, lookup_set *L, ldir_err *e)
{
    memset(L, 0, sizeof *L);
    FILE *f;
    int rc = fs_fopen_regular(path, &f, e);
    if (rc) return rc;
    long n = -1;
    if (fseek(f, 0, SEEK_END) == 0) n = ftell(f);
    if (n < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return err_set(e, LDIR_EIO, path, 0, "cannot determine the file size");
    }
    if ((unsigned long)n > LDIR_ALLOC_MAX) {
        fclose(f);
        return err_set(e, LDIR_EFORMAT, path, 0, "file too large (%ld bytes)", n);
    }
    uint8_t *buf = ldir_malloc((size_t)n);
    if (!buf) {
        fclose(f);
        return err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
    }
    size_t got = fread(buf, 1, (size_t)n, f);
    int bad = ferror(f);
    fclose(f);
    if (bad || got != (size_t)n) {
        ldir_free(buf);
        return err_set(e, LDIR_EIO, path, 0, "read failed");
    }
    rc = lookup_decode(buf, got, path, npatch_known, L, e);
    ldir_free(buf);
    return rc;
}
