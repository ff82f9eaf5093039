/* store.c: the adaptive patch store (store.h has the format). Little-endian encoding is done byte
 * by byte (core/le.h) so the file is the same on every host; the reader trusts no number before
 * checking it. */
#include "data/store.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/le.h"

/* ---- normals: octahedral snorm16 (Cigolle et al. 2014, section 3.1 "oct") ---- */

#define STORE_SNORM16_MAX 32767.0 /* snorm16: the code 32767 stands for 1.0, -32767 for -1.0 */
#define STORE_NORMAL_BYTES 4u     /* per pixel: two i16 */

static double store_sign(double x) { return x >= 0 ? 1.0 : -1.0; } /* sign(0) = +1: one code */

void store_normal_encode(const float n[3], int16_t q[2])
{
    const double l1 = fabs((double)n[0]) + fabs((double)n[1]) + fabs((double)n[2]);
    if (!(isfinite(l1) && l1 > 0)) { /* zero or not finite: unknown */
        q[0] = q[1] = STORE_NORMAL_NONE;
        return;
    }
    /* project onto the octahedron |x| + |y| + |z| = 1, fold the lower half over the diagonals */
    const double x = n[0] / l1, y = n[1] / l1, z = n[2] / l1;
    double uv[2] = {x, y};
    if (z < 0) {
        uv[0] = (1.0 - fabs(y)) * store_sign(x);
        uv[1] = (1.0 - fabs(x)) * store_sign(y);
    }
    for (int k = 0; k < 2; k++) {
        const double c = uv[k] < -1 ? -1 : uv[k] > 1 ? 1 : uv[k];
        q[k] = (int16_t)lround(c * STORE_SNORM16_MAX);
    }
}

void store_normal_decode(const int16_t q[2], float n[3])
{
    if (q[0] == STORE_NORMAL_NONE && q[1] == STORE_NORMAL_NONE) {
        n[0] = n[1] = n[2] = 0.0f;
        return;
    }
    /* -32768 alone (not the "none" pair) is a valid snorm16 code: it clamps to -1 */
    const double u = fmax(q[0] / STORE_SNORM16_MAX, -1.0), v = fmax(q[1] / STORE_SNORM16_MAX, -1.0);
    double x = u, y = v;
    const double z = 1.0 - fabs(u) - fabs(v);
    if (z < 0) {
        x = (1.0 - fabs(v)) * store_sign(u);
        y = (1.0 - fabs(u)) * store_sign(v);
    }
    /* |(x, y, z)|_1 = 1 on the whole square, so the length is at least 1/sqrt(3): no division by
     * zero, and every code gives a finite unit vector */
    const double l = sqrt(x * x + y * y + z * z);
    n[0] = (float)(x / l);
    n[1] = (float)(y / l);
    n[2] = (float)(z / l);
}

/* ---- reading ---- */

#define STORE_FNV_OFFSET 14695981039346656037ULL
#define STORE_FNV_PRIME 1099511628211ULL

static uint64_t store_fnv(uint64_t h, const uint8_t *b, size_t n)
{
    for (size_t i = 0; i < n; i++) h = (h ^ b[i]) * STORE_FNV_PRIME;
    return h;
}

/* The writer's fwrite, adding the bytes to the checksum. */
static int store_put(store_writer *w, const void *b, size_t n)
{
    w->sum = store_fnv(w->sum, b, n);
    return fwrite(b, 1, n, w->f) == n ? 0 : -1;
}

static int store_pread(int fd, void *buf, size_t n, uint64_t off, const char *path, ldir_err *e)
{
    uint8_t *p = buf;
    while (n > 0) {
        ssize_t r = pread(fd, p, n, (off_t)off);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return err_set(e, LDIR_EIO, path, 0, "read failed at byte %llu: %s",
                                   (unsigned long long)off, r < 0 ? strerror(errno) : "end of file");
        p += r;
        n -= (size_t)r;
        off += (uint64_t)r;
    }
    return 0;
}

void store_close(store *s)
{
    if (!s) return;
    if (s->fd > 0) close(s->fd);
    ldir_free(s->view_w);
    ldir_free(s->view_h);
    ldir_free(s->index);
    memset(s, 0, sizeof *s);
    s->fd = -1;
}

int store_open(const char *dir, store *s, ldir_err *e)
{
    char path[1024];
    memset(s, 0, sizeof *s);
    s->fd = -1;
    if (fs_join(path, sizeof path, dir, STORE_FILE, e)) return e ? e->code : LDIR_EUSAGE;
    return store_open_file(path, s, e);
}

/* Every byte after the header against the header's checksum want (0: a file from before it, not
 * checked): a patch with flipped bytes would otherwise render a different picture. */
static int store_check_sum(int fd, uint64_t real, uint64_t want, const char *path, ldir_err *e)
{
    if (!want) return 0;
    uint8_t chunk[16384];
    uint64_t sum = STORE_FNV_OFFSET;
    for (uint64_t off = STORE_HEADER_BYTES; off < real;) {
        const size_t n = real - off < sizeof chunk ? (size_t)(real - off) : sizeof chunk;
        int rc = store_pread(fd, chunk, n, off, path, e);
        if (rc) return rc;
        sum = store_fnv(sum, chunk, n);
        off += n;
    }
    if (sum != want && !(sum == 0 && want == 1)) /* the writer stores a 0 sum as 1 */
        return err_set(e, LDIR_EFORMAT, path, 0, "checksum %016llx, the header says %016llx: the file is "
                       "damaged (run ldir prep again)", (unsigned long long)sum, (unsigned long long)want);
    return 0;
}

/* Index record i (STORE_RECORD_BYTES at rec) into s->index[i], validated against the views' sizes
 * (s->view_w/h, nview) and the data block [off_data, off_views). */
static int store_read_record(store *s, const uint8_t *rec, uint32_t i, uint32_t nview, uint64_t per_px,
                             uint64_t off_data, uint64_t off_views, const char *path, ldir_err *e)
{
    store_entry *en = &s->index[i];
    en->id = le_get_u32(rec);
    en->view = le_get_u32(rec + 4);
    en->found_view = le_get_u32(rec + 8);
    en->x0 = le_get_u32(rec + 12);
    en->y0 = le_get_u32(rec + 16);
    en->x1 = le_get_u32(rec + 20);
    en->y1 = le_get_u32(rec + 24);
    en->flags = le_get_u32(rec + 28);
    en->y_min = le_get_f64(rec + 32);
    en->y_max = le_get_f64(rec + 40);
    en->offset = le_get_u64(rec + 48);
    en->size = le_get_u64(rec + 56);
    if (en->id != i) return err_set(e, LDIR_EFORMAT, path, 0, "patch %u: id field is %u", i, en->id);
    if (en->view >= nview || en->found_view >= nview)
        return err_set(e, LDIR_EFORMAT, path, 0, "patch %u: view id %u (found in %u) out of range "
                       "(%u views)", i, en->view, en->found_view, nview);
    if (en->x0 >= en->x1 || en->y0 >= en->y1 || en->x1 > s->view_w[en->view] ||
        en->y1 > s->view_h[en->view])
        return err_set(e, LDIR_EFORMAT, path, 0, "patch %u: rectangle [%u,%u)x[%u,%u) not inside "
                       "view %u (%ux%u)", i, en->x0, en->x1, en->y0, en->y1, en->view,
                       s->view_w[en->view], s->view_h[en->view]);
    if (!isfinite(en->y_min) || !isfinite(en->y_max) || en->y_min > en->y_max)
        return err_set(e, LDIR_EFORMAT, path, 0, "patch %u: bad y-range", i);
    const uint64_t area = (uint64_t)(en->x1 - en->x0) * (en->y1 - en->y0);
    if (en->size != per_px * area || en->offset < off_data || en->offset > off_views ||
        en->size > off_views - en->offset)
        return err_set(e, LDIR_EFORMAT, path, 0, "patch %u: bytes [%llu, +%llu) out of range or "
                       "size not %u w h", i, (unsigned long long)en->offset,
                       (unsigned long long)en->size, (unsigned)per_px);
    return 0;
}

int store_open_file(const char *path, store *s, ldir_err *e)
{
    memset(s, 0, sizeof *s);
    s->fd = -1;
    if (strlen(path) >= sizeof s->path) return err_set(e, LDIR_EUSAGE, path, 0, "path too long");
    strcpy(s->path, path);
    uint8_t *tab = NULL;
    int fd;
    int rc = fs_open_regular(path, &fd, e);
    if (rc) return rc;
    s->fd = fd;
    struct stat st;
    if (fstat(fd, &st) != 0) { rc = err_set(e, LDIR_EIO, path, 0, "cannot stat"); goto fail; }
    const uint64_t real = (uint64_t)st.st_size;
    uint8_t h[STORE_HEADER_BYTES];
    if (real < STORE_HEADER_BYTES) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "truncated: %llu bytes, header needs %u",
                     (unsigned long long)real, STORE_HEADER_BYTES);
        goto fail;
    }
    if ((rc = store_pread(fd, h, sizeof h, 0, path, e))) goto fail;
    if (memcmp(h, STORE_MAGIC, 8) != 0) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "bad magic (not an ldir patch store)");
        goto fail;
    }
    const uint32_t version = le_get_u32(h + 8), flags = le_get_u32(h + 12);
    const uint32_t nview = le_get_u32(h + 16), npatch = le_get_u32(h + 20);
    const uint64_t fsize = le_get_u64(h + 24), off_data = le_get_u64(h + 32);
    const uint64_t off_views = le_get_u64(h + 40), off_index = le_get_u64(h + 48);
    if (version != STORE_VERSION) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "version %u, expected %u", version, STORE_VERSION);
        goto fail;
    }
    if ((flags & ~STORE_FLAG_NORMALS) != 0) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "unknown flags 0x%x", flags);
        goto fail;
    }
    /* bytes per pixel: RGB 3 + depth 4 + valid 1 (+ normal 4) */
    const uint64_t per_px = 8u + (flags & STORE_FLAG_NORMALS ? STORE_NORMAL_BYTES : 0u);
    if (fsize != real) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "size field says %llu bytes, file has %llu (truncated?)",
                     (unsigned long long)fsize, (unsigned long long)real);
        goto fail;
    }
    if (nview == 0 || nview > STORE_MAX_VIEWS || npatch > STORE_MAX_PATCHES) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "counts out of range: %u views, %u patches", nview,
                     npatch);
        goto fail;
    }
    /* counts are bounded above, so these sums cannot overflow 64 bits */
    if (off_data != STORE_HEADER_BYTES || off_views < off_data || off_views > real ||
        off_index != off_views + 8ull * nview || off_index + (uint64_t)STORE_RECORD_BYTES * npatch != real) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "block offsets out of range (data %llu, views %llu, "
                     "index %llu, size %llu)", (unsigned long long)off_data,
                     (unsigned long long)off_views, (unsigned long long)off_index,
                     (unsigned long long)real);
        goto fail;
    }
    if ((rc = store_check_sum(fd, real, le_get_u64(h + 56), path, e))) goto fail;
    /* the tables are now known to fit in the file: allocation is bounded by its size */
    const size_t tab_bytes = (size_t)(real - off_views);
    tab = ldir_malloc(tab_bytes ? tab_bytes : 1);
    s->view_w = ldir_malloc(sizeof *s->view_w * nview);
    s->view_h = ldir_malloc(sizeof *s->view_h * nview);
    s->index = ldir_malloc(sizeof *s->index * (npatch ? npatch : 1));
    if (!tab || !s->view_w || !s->view_h || !s->index) {
        rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory for the index");
        goto fail;
    }
    if ((rc = store_pread(fd, tab, tab_bytes, off_views, path, e))) goto fail;
    for (uint32_t v = 0; v < nview; v++) {
        s->view_w[v] = le_get_u32(tab + 8 * v);
        s->view_h[v] = le_get_u32(tab + 8 * v + 4);
        if (s->view_w[v] < 1 || s->view_h[v] < 1 || s->view_w[v] > 16384 || s->view_h[v] > 16384) {
            rc = err_set(e, LDIR_EFORMAT, path, 0, "view %u: resolution %ux%u out of range", v,
                         s->view_w[v], s->view_h[v]);
            goto fail;
        }
    }
    const uint8_t *rec = tab + 8ull * nview;
    for (uint32_t i = 0; i < npatch; i++, rec += STORE_RECORD_BYTES)
        if ((rc = store_read_record(s, rec, i, nview, per_px, off_data, off_views, path, e))) goto fail;
    ldir_free(tab);
    s->flags = flags;
    s->nview = nview;
    s->npatch = npatch;
    s->file_size = real;
    return 0;
fail:
    ldir_free(tab);
    store_close(s);
    return rc;
}

void store_patch_free(store_patch *p)
{
    if (!p) return;
    ldir_free(p->rgb);
    ldir_free(p->depth);
    ldir_free(p->valid);
    ldir_free(p->normal);
    memset(p, 0, sizeof *p);
}

int store_load_patch(const store *s, uint32_t i, store_patch *p, ldir_err *e)
{
    memset(p, 0, sizeof *p);
    if (i >= s->npatch)
        return err_set(e, LDIR_EUSAGE, s->path, 0, "patch %u out of range (%u patches)", i, s->npatch);
    const store_entry *en = &s->index[i];
    const size_t n = (size_t)(en->x1 - en->x0) * (en->y1 - en->y0); /* <= 16384^2, checked */
    uint8_t *raw = ldir_malloc((size_t)en->size);
    p->rgb = ldir_malloc(3 * n * sizeof *p->rgb);
    p->depth = ldir_malloc(n * sizeof *p->depth);
    p->valid = ldir_malloc(n);
    const int has_nrm = (s->flags & STORE_FLAG_NORMALS) != 0;
    if (has_nrm) p->normal = ldir_malloc(3 * n * sizeof *p->normal);
    int rc = 0;
    if (!raw || !p->rgb || !p->depth || !p->valid || (has_nrm && !p->normal)) {
        rc = err_set(e, LDIR_ENOMEM, s->path, 0, "patch %u: out of memory", i);
        goto fail;
    }
    if ((rc = store_pread(s->fd, raw, (size_t)en->size, en->offset, s->path, e))) goto fail;
    const uint8_t *c = raw, *z = raw + 3 * n, *m = raw + 7 * n, *q = raw + 8 * n;
    for (size_t k = 0; k < n; k++) {
        const float d = le_get_f32(z + 4 * k);
        if (m[k] > 1 || (m[k] && !(isfinite(d) && d > 0))) {
            rc = err_set(e, LDIR_EFORMAT, s->path, 0, "patch %u pixel %zu: bad valid flag or depth",
                         i, k);
            goto fail;
        }
        p->valid[k] = m[k];
        p->depth[k] = m[k] ? d : 0.0f;
        for (int ch = 0; ch < 3; ch++) p->rgb[3 * k + ch] = m[k] ? c[3 * k + ch] / 255.0f : 0.0f;
        if (!has_nrm) continue;
        /* a code on an invalid pixel is ignored: there is no surface to have a normal */
        int16_t code[2] = {STORE_NORMAL_NONE, STORE_NORMAL_NONE};
        if (m[k])
            for (int t = 0; t < 2; t++)
                code[t] = le_get_i16(q + 4 * k + 2 * t);
        store_normal_decode(code, p->normal + 3 * k);
    }
    ldir_free(raw);
    p->id = i;
    p->view = en->view;
    p->found_view = en->found_view;
    p->flags = en->flags;
    p->x0 = (int)en->x0;
    p->y0 = (int)en->y0;
    p->x1 = (int)en->x1;
    p->y1 = (int)en->y1;
    p->w = p->x1 - p->x0;
    p->h = p->y1 - p->y0;
    p->y_min = en->y_min;
    p->y_max = en->y_max;
    return 0;
fail:
    ldir_free(raw);
    store_patch_free(p);
    return rc;
}

/* ---- writing ---- */

int store_writer_open(store_writer *w, const char *path, uint32_t nview, const int *view_w,
                      const int *view_h, ldir_err *e)
{
    memset(w, 0, sizeof *w);
    if (nview == 0 || nview > STORE_MAX_VIEWS)
        return err_set(e, LDIR_EUSAGE, path, 0, "%u views out of range", nview);
    if (strlen(path) >= sizeof w->path) return err_set(e, LDIR_EUSAGE, path, 0, "path too long");
    strcpy(w->path, path);
    w->view_w = ldir_malloc(nview * sizeof *w->view_w);
    w->view_h = ldir_malloc(nview * sizeof *w->view_h);
    if (!w->view_w || !w->view_h) {
        ldir_free(w->view_w);
        ldir_free(w->view_h);
        memset(w, 0, sizeof *w);
        return err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
    }
    for (uint32_t v = 0; v < nview; v++) {
        LDIR_ASSERT(view_w[v] >= 1 && view_h[v] >= 1);
        w->view_w[v] = (uint32_t)view_w[v];
        w->view_h[v] = (uint32_t)view_h[v];
    }
    w->nview = nview;
    w->f = fopen(path, "wb");
    if (!w->f) {
        int rc = err_set(e, LDIR_EIO, path, 0, "cannot create: %s", strerror(errno));
        ldir_free(w->view_w);
        ldir_free(w->view_h);
        memset(w, 0, sizeof *w);
        return rc;
    }
    uint8_t h[STORE_HEADER_BYTES] = {0}; /* rewritten by close */
    if (fwrite(h, 1, sizeof h, w->f) != sizeof h) {
        int rc = err_set(e, LDIR_EIO, path, 0, "write failed");
        store_writer_abort(w);
        return rc;
    }
    w->pos = STORE_HEADER_BYTES;
    w->sum = STORE_FNV_OFFSET;
    return 0;
}

static void store_writer_release(store_writer *w)
{
    if (w->f) fclose(w->f);
    ldir_free(w->view_w);
    ldir_free(w->view_h);
    ldir_free(w->index);
    ldir_free(w->buf);
    char path[sizeof w->path];
    memcpy(path, w->path, sizeof path);
    memset(w, 0, sizeof *w);
    memcpy(w->path, path, sizeof path);
}

void store_writer_abort(store_writer *w)
{
    store_writer_release(w);
    if (w->path[0]) remove(w->path);
}

int store_writer_add(store_writer *w, const store_meta *m, const float *rgb, const float *depth,
                     const uint8_t *valid, uint32_t *id, ldir_err *e)
{
    LDIR_ASSERT(w->f && m->view < w->nview && m->found_view < w->nview);
    LDIR_ASSERT(m->x0 >= 0 && m->y0 >= 0 && m->x0 < m->x1 && m->y0 < m->y1 &&
                (uint32_t)m->x1 <= w->view_w[m->view] && (uint32_t)m->y1 <= w->view_h[m->view]);
    if (w->npatch >= STORE_MAX_PATCHES)
        return err_set(e, LDIR_ERANGE, w->path, 0, "more than %u patches", STORE_MAX_PATCHES);
    if (ldir_grow((void **)&w->index, &w->cap, (size_t)w->npatch + 1, sizeof *w->index, 256))
        return err_set(e, LDIR_ENOMEM, w->path, 0, "out of memory");
    const size_t n = (size_t)(m->x1 - m->x0) * (size_t)(m->y1 - m->y0);
    const size_t bytes = (8 + STORE_NORMAL_BYTES) * n; /* n <= 16384^2: no overflow */
    if (bytes > w->buf_cap) {
        uint8_t *nb = ldir_realloc(w->buf, bytes);
        if (!nb) return err_set(e, LDIR_ENOMEM, w->path, 0, "out of memory");
        w->buf = nb;
        w->buf_cap = bytes;
    }
    uint8_t *c = w->buf, *z = w->buf + 3 * n, *v = w->buf + 7 * n, *q = w->buf + 8 * n;
    for (size_t k = 0; k < n; k++) {
        const int ok = valid[k] != 0;
        for (int ch = 0; ch < 3; ch++) {
            double x = ok ? rgb[3 * k + ch] : 0.0;
            x = x < 0 ? 0 : x > 1 ? 1 : x;
            c[3 * k + ch] = (uint8_t)lround(x * 255.0);
        }
        le_put_f32(z + 4 * k, ok ? depth[k] : 0.0f);
        v[k] = (uint8_t)ok;
        int16_t code[2] = {STORE_NORMAL_NONE, STORE_NORMAL_NONE}; /* invalid pixels: none */
        if (ok && m->normal) store_normal_encode(m->normal + 3 * k, code);
        for (int t = 0; t < 2; t++) le_put_i16(q + 4 * k + 2 * t, code[t]);
    }
    if (store_put(w, w->buf, bytes))
        return err_set(e, LDIR_EIO, w->path, 0, "write failed: %s", strerror(errno));
    store_entry *en = &w->index[w->npatch];
    en->id = w->npatch;
    en->view = m->view;
    en->found_view = m->found_view;
    en->x0 = (uint32_t)m->x0;
    en->y0 = (uint32_t)m->y0;
    en->x1 = (uint32_t)m->x1;
    en->y1 = (uint32_t)m->y1;
    en->flags = m->flags;
    en->y_min = m->y_min;
    en->y_max = m->y_max;
    en->offset = w->pos;
    en->size = (uint64_t)bytes;
    w->pos += en->size;
    if (id) *id = w->npatch;
    w->npatch++;
    return 0;
}

int store_writer_close(store_writer *w, ldir_err *e)
{
    LDIR_ASSERT(w->f);
    int rc = 0;
    const uint64_t off_views = w->pos, off_index = off_views + 8ull * w->nview;
    const uint64_t fsize = off_index + (uint64_t)STORE_RECORD_BYTES * w->npatch;
    uint8_t b[STORE_RECORD_BYTES];
    for (uint32_t v = 0; v < w->nview && !rc; v++) {
        le_put_u32(b, w->view_w[v]);
        le_put_u32(b + 4, w->view_h[v]);
        if (store_put(w, b, 8)) rc = 1;
    }
    for (uint32_t i = 0; i < w->npatch && !rc; i++) {
        const store_entry *en = &w->index[i];
        le_put_u32(b, en->id);
        le_put_u32(b + 4, en->view);
        le_put_u32(b + 8, en->found_view);
        le_put_u32(b + 12, en->x0);
        le_put_u32(b + 16, en->y0);
        le_put_u32(b + 20, en->x1);
        le_put_u32(b + 24, en->y1);
        le_put_u32(b + 28, en->flags);
        le_put_f64(b + 32, en->y_min);
        le_put_f64(b + 40, en->y_max);
        le_put_u64(b + 48, en->offset);
        le_put_u64(b + 56, en->size);
        if (store_put(w, b, STORE_RECORD_BYTES)) rc = 1;
    }
    uint8_t h[STORE_HEADER_BYTES] = {0};
    memcpy(h, STORE_MAGIC, 8);
    le_put_u32(h + 8, STORE_VERSION);
    le_put_u32(h + 12, STORE_FLAG_NORMALS);
    le_put_u32(h + 16, w->nview);
    le_put_u32(h + 20, w->npatch);
    le_put_u64(h + 24, fsize);
    le_put_u64(h + 32, STORE_HEADER_BYTES);
    le_put_u64(h + 40, off_views);
    le_put_u64(h + 48, off_index);
    le_put_u64(h + 56, w->sum ? w->sum : 1); /* 0 would mean "no checksum" */
    if (!rc && (fseek(w->f, 0, SEEK_SET) != 0 || fwrite(h, 1, sizeof h, w->f) != sizeof h)) rc = 1;
    if (fclose(w->f) != 0) rc = 1;
    w->f = NULL;
    if (rc) {
        rc = err_set(e, LDIR_EIO, w->path, 0, "write failed: %s", strerror(errno));
        store_writer_abort(w);
        return rc;
    }
    store_writer_release(w);
    return 0;
}
