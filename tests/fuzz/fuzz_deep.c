/* fuzz_deep.c: libFuzzer harness for the deep EXR reader (fuzz_deep in fuzz_entry.c; docs/fuzzing.md). */
#include "fuzz_entry.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_deep(data, size);
    return 0;
}
