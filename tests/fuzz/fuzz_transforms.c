/* fuzz_transforms.c: libFuzzer harness for the transforms reader (fuzz_transforms in fuzz_entry.c; docs/fuzzing.md). */
#include "fuzz_entry.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_transforms(data, size);
    return 0;
}
