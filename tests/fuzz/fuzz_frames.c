/* fuzz_frames.c: libFuzzer harness for frame specs and patterns (fuzz_frames in fuzz_entry.c;
 * docs/fuzzing.md). */
#include "fuzz_entry.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_frames(data, size);
    return 0;
}
