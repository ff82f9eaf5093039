/* prep_source.c: adaptive/source.txt, written by prep and checked by the renderer (see
 * prep_source.h). */
#include "data/prep_source.h"

#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

#include "data/dsint.h"
#include "core/alloc.h"
#include "core/checksum.h"
#include "core/fsutil.h"
#include "core/lex.h"
#include "core/log.h"
#include "data/layout.h"
#include "data/store.h"

/* The files of adaptive/ the renderer reads, in the order source.txt lists them. */
static const char *const prep_source_files[] = {STORE_FILE, PREP_LOOKUP};
#define PREP_SOURCE_NFILES 2

/* The CRC-32 of the dataset's scene.scene; *have = 0 when it has none (an import). */
static int prep_source_scene(const dataset *ds, uint32_t *crc, int *have, ldir_err *e)
{
    char path[DATASET_PATH_MAX];
    int rc = fs_join(path, sizeof path, ds->dir, DATASET_SCENE, e);
    *have = 0;
    *crc = 0;
    if (rc || !fs_exists(path)) return rc;
    *have = 1;
    return cksum_file(path, crc, NULL, e);
}

int prep_source_write(const char *dir, const dataset *ds, ldir_err *e)
{
    uint64_t fp;
    int rc = dataset_fingerprint(ds, &fp, e);
    if (rc) return rc;
    const size_t cap = 256 + (size_t)ds->nviews * 40;
    char *buf = ldir_malloc(cap), path[DATASET_PATH_MAX], hex[CKSUM_HEX_LEN + 1];
    if (!buf) return err_set(e, LDIR_ENOMEM, dir, 0, "out of memory");
    size_t n = 0;
#define PS_PUT(...) n += (size_t)snprintf(buf + n, cap - n, __VA_ARGS__)
    PS_PUT("%s %d\n# what this folder was made from and holds (docs/prep-pipeline.md)\n",
           PREP_SOURCE_MAGIC, PREP_SOURCE_VERSION);
    PS_PUT("dataset %016" PRIx64 "\n", fp);
    uint32_t scrc = 0;
    int have_scene = 0;
    if ((rc = prep_source_scene(ds, &scrc, &have_scene, e))) {
        ldir_free(buf);
        return rc;
    }
    cksum_format(scrc, hex);
    PS_PUT("scene %s\nviews %d\n", have_scene ? hex : "-", ds->nviews);
    for (int i = 0; i < ds->nviews; i++) {
        cksum_format(ds->views[i].crc, hex);
        PS_PUT("view %d %s %s\n", i, ds->views[i].sparse ? "sparse" : "dense", ds->has_sums ? hex : "-");
    }
    for (int k = 0; k < PREP_SOURCE_NFILES && !rc; k++) {
        uint32_t crc;
        if (!(rc = fs_join(path, sizeof path, dir, prep_source_files[k], e)) &&
            !(rc = cksum_file(path, &crc, NULL, e))) {
            cksum_format(crc, hex);
            PS_PUT("file %s %s\n", prep_source_files[k], hex);
        }
    }
    if (!rc) PS_PUT("checksum %08x\n", (unsigned)cksum_update(0, buf, n));
#undef PS_PUT
    LDIR_ASSERT(n < cap);
    if (!rc && !(rc = fs_join(path, sizeof path, dir, PREP_SOURCE, e))) rc = fs_write_atomic(path, buf, n, e);
    ldir_free(buf);
    return rc;
}

static int prep_source_hex16(const char *s, uint64_t *out)
{
    char *end = NULL;
    if (strlen(s) != 16) return -1;
    *out = strtoull(s, &end, 16);
    return end && *end == 0 ? 0 : -1;
}

static int prep_source_mismatch(const char *dir, uint64_t want, uint64_t have, ldir_err *e)
{
    return err_set(e, LDIR_EFORMAT, dir, 0,
                   "was prepped from other data (source %016" PRIx64 ", this dataset %016" PRIx64
                   "): run ldir prep again", want, have);
}

/* The `view I SET CRC` line against view i of ds. */
static int prep_source_view(lex *L, const char *dir, const dataset *ds, int i, ldir_err *e)
{
    long id;
    if (!lex_is(L, 0, "view") || lex_want(L, 4, "view", e) || lex_int(L, 1, "view", i, i, &id, e))
        return e->code ? e->code : lex_err(L, e, LDIR_ESYNTAX, "expected 'view %d SET CRC'", i);
    const dataset_view *v = &ds->views[i];
    int sparse;
    if (lex_is(L, 2, "sparse")) sparse = 1;
    else if (lex_is(L, 2, "dense")) sparse = 0;
    else return lex_err(L, e, LDIR_ESYNTAX, "set must be 'dense' or 'sparse', got '%s'", L->tok[2]);
    if (sparse != v->sparse)
        return err_set(e, LDIR_EFORMAT, dir, 0,
                       "view %d (%s) is %s in %s, prep read it as %s: the index was edited or made "
                       "again after prep: run ldir prep again", i, v->file, v->sparse ? "sparse" : "dense",
                       DATASET_INDEX, sparse ? "sparse" : "dense");
    uint32_t crc = 0;
    const int known = !lex_is(L, 3, "-");
    if (known && cksum_parse(L->tok[3], &crc))
        return lex_err(L, e, LDIR_ESYNTAX, "expected a CRC (8 hex digits) or '-', got '%s'", L->tok[3]);
    if (known && ds->has_sums && crc != v->crc)
        return err_set(e, LDIR_EFORMAT, dir, 0,
                       "view %d (%s) is not the one prep read (checksum %08x in %s, prep read %08x): the "
                       "dataset was captured or imported again after prep: run ldir prep again",
                       i, v->file, (unsigned)v->crc, DATASET_INDEX, (unsigned)crc);
    return 0;
}

/* Version 2 after its first line: the dataset, the views, the files, the checksum. */
static int prep_source_v2(lex *L, const char *dir, const dataset *ds, size_t sum_at, uint32_t sum_have,
                          ldir_err *e)
{
    uint64_t want = 0, have = 0;
    long nv;
    if (!lex_next(L) || !lex_is(L, 0, "dataset") || lex_want(L, 2, "dataset", e) ||
        prep_source_hex16(L->tok[1], &want))
        return e->code ? e->code : lex_err(L, e, LDIR_ESYNTAX, "expected 'dataset HEX16'");
    if (!lex_next(L) || !lex_is(L, 0, "scene") || lex_want(L, 2, "scene", e))
        return e->code ? e->code : lex_err(L, e, LDIR_ESYNTAX, "expected 'scene CRC' or 'scene -'");
    uint32_t scrc = 0, shave = 0;
    int has_scene = 0;
    const int known = !lex_is(L, 1, "-");
    if (known && cksum_parse(L->tok[1], &scrc))
        return lex_err(L, e, LDIR_ESYNTAX, "expected a CRC (8 hex digits) or '-', got '%s'", L->tok[1]);
    int rc = prep_source_scene(ds, &shave, &has_scene, e);
    if (rc) return rc;
    if (known && has_scene && scrc != shave)
        return err_set(e, LDIR_EFORMAT, dir, 0,
                       "was prepped from other data: another scene (%s has checksum %08x, prep read %08x): "
                       "run ldir prep again", DATASET_SCENE, (unsigned)shave, (unsigned)scrc);
    if (known != has_scene)
        return err_set(e, LDIR_EFORMAT, dir, 0, "was prepped from other data: the dataset %s a %s, prep's "
                       "%s: run ldir prep again", has_scene ? "has" : "has no", DATASET_SCENE,
                       known ? "had one" : "had none");
    if (!lex_next(L) || !lex_is(L, 0, "views") || lex_want(L, 2, "views", e) ||
        lex_int(L, 1, "views", 1, DATASET_MAX_VIEWS, &nv, e))
        return e->code ? e->code : lex_err(L, e, LDIR_ESYNTAX, "expected 'views N'");
    if (nv != ds->nviews)
        return err_set(e, LDIR_EFORMAT, dir, 0, "was prepped from %ld views, the dataset has %d: run ldir "
                       "prep again", nv, ds->nviews);
    for (int i = 0; i < ds->nviews; i++) {
        if (!lex_next(L)) return lex_err(L, e, LDIR_EFORMAT, "file ends before view %d", i);
        if ((rc = prep_source_view(L, dir, ds, i, e))) return rc;
    }
    uint32_t crc[PREP_SOURCE_NFILES];
    for (int k = 0; k < PREP_SOURCE_NFILES; k++) {
        if (!lex_next(L) || !lex_is(L, 0, "file") || lex_want(L, 3, "file", e) ||
            !lex_is(L, 1, prep_source_files[k]) || cksum_parse(L->tok[2], &crc[k]))
            return e->code ? e->code : lex_err(L, e, LDIR_ESYNTAX, "expected 'file %s CRC'", prep_source_files[k]);
    }
    uint32_t sum_want;
    if ((rc = dsint_parse_index_sum(L, lex_next(L), sum_at, &sum_want, e))) return rc;
    if (sum_want != sum_have)
        return err_set(e, LDIR_EFORMAT, L->path, 0, "checksum mismatch (index says %08x, file has %08x)",
                       (unsigned)sum_want, (unsigned)sum_have);
    if ((rc = dataset_fingerprint(ds, &have, e))) return rc;
    if (have != want) return prep_source_mismatch(dir, want, have, e);
    char path[DATASET_PATH_MAX];
    for (int k = 0; k < PREP_SOURCE_NFILES; k++)
        if ((rc = fs_join(path, sizeof path, dir, prep_source_files[k], e)) || (rc = cksum_verify(path, crc[k], e)))
            return rc;
    return 0;
}

int prep_source_check(const char *dir, const dataset *ds, ldir_err *e)
{
    char file[DATASET_PATH_MAX];
    int rc = fs_join(file, sizeof file, dir, PREP_SOURCE, e);
    if (rc) return rc;
    if (!fs_exists(file)) {
        log_warn("%s: no %s (prepped by an older ldir): cannot check it was made from this dataset", dir,
                 PREP_SOURCE);
        return 0;
    }
    lex L;
    if ((rc = lex_open(&L, file, (size_t)1 << 24, e))) return rc;
    size_t sum_at = 0;
    const uint32_t sum_have = dsint_index_sum(L.buf, L.len, &sum_at);
    uint64_t want = 0, have = 0;
    if (!lex_next(&L) || !lex_is(&L, 0, PREP_SOURCE_MAGIC)) {
        rc = lex_err(&L, e, LDIR_EFORMAT, "expected '%s %d' on the first line", PREP_SOURCE_MAGIC,
                     PREP_SOURCE_VERSION);
    } else if (lex_is(&L, 1, "2") && L.ntok == 2) {
        rc = prep_source_v2(&L, dir, ds, sum_at, sum_have, e);
    } else if (lex_want(&L, 3, PREP_SOURCE_MAGIC, e) || !lex_is(&L, 1, "1") || prep_source_hex16(L.tok[2], &want)) {
        rc = lex_err(&L, e, LDIR_EFORMAT, "expected '%s 2' or '%s 1 HEX16'", PREP_SOURCE_MAGIC, PREP_SOURCE_MAGIC);
    } else if (!(rc = dataset_fingerprint(ds, &have, e)) && have != want) {
        rc = prep_source_mismatch(dir, want, have, e);
    }
    lex_close(&L);
    return rc;
}
