/* fuzz_exrcore.c: libFuzzer harness for the OpenEXRCore reader (fuzz_exrcore in fuzz_entry.c;
 * docs/fuzzing.md). */
#include "fuzz_entry.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t len)
{
    fuzz_exrcore(data, len);
    return 0;
}
