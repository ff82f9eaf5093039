/* fuzz_colmap.c: libFuzzer harness for the colmap reader (fuzz_colmap in fuzz_entry.c; docs/fuzzing.md). */
#include "fuzz_entry.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_colmap(data, size);
    return 0;
}
