/* fuzz_entry.h: "bytes -> call one ldir reader" for every reader that takes a file from outside
 * (docs/fuzzing.md). The libFuzzer harnesses (tests/fuzz/fuzz_<reader>.c) and the cmocka replay of
 * the corpora (tests/unit/test_fuzz_regress.c) call the same functions, so a crash input saved in
 * tests/fuzz/regress/<reader>/ is replayed by `make test` without clang's fuzzer runtime.
 *
 *     const fuzz_reader *r = fuzz_find("scene");
 *     int rc = r->run(data, len);     // the reader's ldir_err code: 0 = accepted
 *     fuzz_cleanup();                 // optional: also registered with atexit
 *
 * What a run checks besides "no crash, no leak, no undefined behaviour" (sanitizers): every refusal
 * comes back as e.code == rc in 1..LDIR_E_COUNT-1 with a message "FILE[:LINE]: ..." that starts with
 * the name the reader was given, and a failed read leaves
 * its output empty; every acceptance gives an output that keeps the reader header's promises (counts
 * in range, values finite, ...) and, where a writer exists, writing it back and reading it again
 * gives the same values (the header's round-trip promise). A broken promise is a bug: LDIR_ASSERT
 * aborts, which libFuzzer reports as a crash.
 *
 * File readers get their bytes through a scratch folder made once per process
 * ($TMPDIR or /tmp, "ldir-fuzz.XXXXXX", removed at exit). The view EXR reader gets a minimal
 * views.txt (one 8x4 view) next to DENSE/0000.exr.
 *
 * LDIR_FUZZ_VERBOSE set in the environment: every refusal's message is printed to stderr.
 *
 * fuzz_strict = 0 (the replay's allocation-failure pass) skips the round trips, whose writers
 * would see the injected failures too; the refusal checks stay.
 */
#ifndef LDIR_FUZZ_ENTRY_H
#define LDIR_FUZZ_ENTRY_H

#include <stddef.h>
#include <stdint.h>

typedef int (*fuzz_fn)(const uint8_t *data, size_t len);

typedef struct fuzz_reader {
    const char *name; /* folder name under tests/fuzz/corpus and tests/fuzz/regress */
    fuzz_fn run;
} fuzz_reader;

/* Resolution of the one view of the EXR harness's views.txt. */
#define FUZZ_EXR_W 8
#define FUZZ_EXR_H 4

extern int fuzz_strict;

int fuzz_scene(const uint8_t *data, size_t len);    /* scene_parse */
int fuzz_path(const uint8_t *data, size_t len);     /* path_parse */
int fuzz_params(const uint8_t *data, size_t len);   /* params_parse_mem */
int fuzz_lookup(const uint8_t *data, size_t len);   /* lookup_decode, and lookup_read on a file */
int fuzz_views(const uint8_t *data, size_t len);    /* dataset_read_index (views.txt) */
int fuzz_rangemap(const uint8_t *data, size_t len); /* rangemap_read */
int fuzz_ppm(const uint8_t *data, size_t len);      /* rangemap_ppm_read */
int fuzz_exr(const uint8_t *data, size_t len);      /* dataset_load_view -> img_probe, img_read */
int fuzz_exrcore(const uint8_t *data, size_t len);  /* exrc_probe, exrc_read_matrix, exrc_read */
int fuzz_store(const uint8_t *data, size_t len);    /* store_open_file, store_load_patch */
int fuzz_transforms(const uint8_t *data, size_t len); /* transforms_parse */
int fuzz_colmap(const uint8_t *data, size_t len);   /* colmap_parse (cameras.txt "=" images.txt) */
int fuzz_frames(const uint8_t *data, size_t len);   /* frames_parse, frames_name */
int fuzz_deep(const uint8_t *data, size_t len);     /* deepexr_read (render/deepexr.h) */

/* Every reader above, in that order; *n receives the count. */
const fuzz_reader *fuzz_readers(int *n);
/* By name; NULL if unknown. */
const fuzz_reader *fuzz_find(const char *name);
/* Remove the scratch folder (idempotent). */
void fuzz_cleanup(void);

/* libFuzzer's entry (defined by each harness, declared here for -Wmissing-prototypes). */
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#endif
