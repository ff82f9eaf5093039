#!/bin/sh
# fuzz.sh: build the libFuzzer harnesses (tests/fuzz/fuzz_<reader>.c) with clang
# -fsanitize=fuzzer,address,undefined against only the library sources the readers need, then run
# each for a bounded time. Exits 1 if any harness found a crash, leak, timeout or sanitizer report
# (its input is kept in build-fuzz/artifacts/<reader>/), 2 if the build fails, 0 otherwise.
#
#   scripts/fuzz.sh [SECONDS] [READER...]   # default 30 s each, every reader
#   scripts/fuzz.sh --build                 # build only
#   scripts/fuzz.sh --seeds                 # (re)write the generated seeds of tests/fuzz/corpus
# Environment: FUZZ_BUILD (default ROOT/build-fuzz), CC/CXX for clang (default clang, clang++),
# FUZZ_JOBS parallel compiles (default 2). See docs/fuzzing.md.
set -u
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT" || exit 2
OUT=${FUZZ_BUILD:-$ROOT/build-fuzz}
FCC=clang
FCXX=clang++
case "${CC:-}" in *clang*) FCC=$CC ;; esac
case "${CXX:-}" in *clang*) FCXX=$CXX ;; esac
JOBS=${FUZZ_JOBS:-2}

MODE=run
SECS=30
case "${1:-}" in
  --build) MODE=build; shift ;;
  --seeds) MODE=seeds; shift ;;
  ''|*[!0-9]*) ;;
  *) SECS=$1; shift ;;
esac
READERS=${*:-}
if [ -z "$READERS" ]; then
  READERS=$(ls tests/fuzz/fuzz_*.c | sed 's|.*/fuzz_||; s|\.c$||' | grep -v '^entry$')
fi

# The readers and what they call; nothing else of the library is compiled. data/store.c joins
# when it exists (its harness is fuzz_store.c).
LIBSRC="src/core/alloc.c src/core/camera.c src/core/err.c src/core/frames.c src/core/fsutil.c src/core/interrupt.c
src/core/checksum.c src/core/lex.c src/core/log.c src/core/vmath.c src/scene/scene.c src/scene/path.c src/prep/params.c
src/data/lookup_table.c src/data/dataset.c src/data/dsint.c src/capture/rangemap.c src/capture/import.c
src/capture/turntable.c src/capture/transforms.c src/capture/colmap.c src/image/oiio.cpp src/image/srgb.c src/image/img.c
src/render/deepexr.c src/render/deepexr_build.c src/render/warp.c
src/image/img_io.c src/image/exr_read.c src/image/exr_write.c"
[ -f src/data/store.c ] && LIBSRC="$LIBSRC src/data/store.c"

PKG_CFLAGS=$(pkg-config --cflags OpenImageIO OpenEXR libcjson zlib) || exit 2
PKG_LIBS=$(pkg-config --libs OpenImageIO OpenEXR libcjson zlib) || exit 2
SAN="-fsanitize=address,undefined -fno-sanitize-recover=all"
# No -ffast-math, same C dialect as the Makefile; warnings are shown but do not stop a fuzz run.
COMMON="-O1 -g -fno-omit-frame-pointer $SAN -Isrc -Itests/fuzz $PKG_CFLAGS"
CFLAGS="-std=c11 -D_XOPEN_SOURCE=700 -D_DEFAULT_SOURCE -Wall -Wextra $COMMON"
CXXFLAGS="-std=c++17 -Wall -Wextra $COMMON"

command -v "$FCC" >/dev/null 2>&1 || { echo "fuzz.sh: $FCC not found" >&2; exit 2; }
mkdir -p "$OUT/obj" || exit 2

# An object is stale if it is missing, older than its source, or older than any header.
stale() {
  [ -f "$1" ] || return 0
  [ "$2" -nt "$1" ] && return 0
  [ -n "$(find src tests/fuzz -name '*.h' -newer "$1" 2>/dev/null | head -n 1)" ]
}

# compile SRC OBJ [EXTRA FLAGS]: in the background, at most JOBS at once.
PIDS=""
NRUN=0
FAILED_BUILD=0
compile() {
  src=$1; obj=$2; shift 2
  stale "$obj" "$src" || return 0
  mkdir -p "$(dirname "$obj")"
  case "$src" in
    *.cpp) set -- $FCXX $CXXFLAGS "$@" -c "$src" -o "$obj" ;;
    *) set -- $FCC $CFLAGS "$@" -c "$src" -o "$obj" ;;
  esac
  echo "  CC $src"
  "$@" &
  PIDS="$PIDS $!"
  NRUN=$((NRUN + 1))
  if [ "$NRUN" -ge "$JOBS" ]; then wait_all; fi
}
wait_all() {
  for p in $PIDS; do wait "$p" || FAILED_BUILD=1; done
  PIDS=""
  NRUN=0
}

LIBOBJ=""
for s in $LIBSRC; do
  o="$OUT/obj/${s%.*}.o"
  compile "$s" "$o" -fsanitize=fuzzer-no-link
  LIBOBJ="$LIBOBJ $o"
done
compile tests/fuzz/fuzz_entry.c "$OUT/obj/fuzz_entry.o" -fsanitize=fuzzer-no-link
for r in $READERS; do
  [ -f "tests/fuzz/fuzz_$r.c" ] || { echo "fuzz.sh: no harness tests/fuzz/fuzz_$r.c" >&2; exit 2; }
  compile "tests/fuzz/fuzz_$r.c" "$OUT/obj/fuzz_$r.o" -fsanitize=fuzzer-no-link
done
[ "$MODE" = seeds ] && compile tests/fuzz/gen_corpus.c "$OUT/obj/gen_corpus.o"
wait_all
[ "$FAILED_BUILD" -eq 0 ] || { echo "fuzz.sh: build failed" >&2; exit 2; }

LINK="$OUT/obj/fuzz_entry.o $LIBOBJ $PKG_LIBS -lstdc++ -lm -lpthread"
for r in $READERS; do
  bin="$OUT/fuzz_$r"
  if stale "$bin" "$OUT/obj/fuzz_$r.o" || [ -n "$(find "$OUT/obj" -name '*.o' -newer "$bin" | head -n 1)" ]; then
    echo "  LD $bin"
    $FCXX $SAN -fsanitize=fuzzer -o "$bin" "$OUT/obj/fuzz_$r.o" $LINK || exit 2
  fi
done

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/tests/lsan.supp:print_suppressions=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

if [ "$MODE" = seeds ]; then
  $FCXX $SAN -o "$OUT/gen_corpus" "$OUT/obj/gen_corpus.o" $LINK || exit 2
  "$OUT/gen_corpus" tests/fuzz/corpus || exit 2
  mkdir -p tests/fuzz/corpus/scene tests/fuzz/corpus/path
  for f in scenes/*.scene; do grep -q '^mesh\|texture image' "$f" || cp "$f" tests/fuzz/corpus/scene/; done
  cp paths/*.path tests/fuzz/corpus/path/
  echo "seeds written to tests/fuzz/corpus"
  exit 0
fi
[ "$MODE" = build ] && exit 0

fail=""
for r in $READERS; do
  work="$OUT/corpus/$r"
  art="$OUT/artifacts/$r"
  # libFuzzer ends without running atexit handlers: give the harness's scratch folder
  # (fuzz_entry.c, under $TMPDIR) a home that is removed here.
  scratch="$OUT/tmp/$r"
  rm -rf "$scratch"
  mkdir -p "$work" "$art" "$scratch"
  dirs="$work"
  for d in "tests/fuzz/corpus/$r" "tests/fuzz/regress/$r"; do [ -d "$d" ] && dirs="$dirs $d"; done
  echo "== fuzz $r for ${SECS}s"
  # -timeout: an input that takes 10 s is a hang; -rss_limit_mb (and the malloc limit, which
  # defaults to it): a header that asks for absurd memory is a finding too.
  limits="-rss_limit_mb=2048"
  # (OpenEXR 3.1 allocates an attribute's declared size before checking it against the file:
  # src/image/oiio.cpp now refuses such headers first; tests/fuzz/regress/exr/ keeps the input.)
  # FUZZ_SEED fixes libFuzzer's seed (CI uses 1, so a run can be repeated); 0 = random.
  if TMPDIR="$scratch" "$OUT/fuzz_$r" -max_total_time="$SECS" -timeout=10 $limits \
       -seed="${FUZZ_SEED:-0}" \
       -artifact_prefix="$art/" -print_final_stats=1 $dirs >"$OUT/fuzz_$r.log" 2>&1; then
    grep -E '^(stat::number_of_executed_units|stat::peak_rss_mb|#[0-9]+ *DONE)' "$OUT/fuzz_$r.log"
  else
    echo "fuzz.sh: $r FAILED; log $OUT/fuzz_$r.log, inputs in $art/:" >&2
    grep -E 'ERROR|SUMMARY|runtime error|Assertion|ldir assert' "$OUT/fuzz_$r.log" | head -n 5 >&2
    ls "$art" >&2
    fail="$fail $r"
  fi
  rm -rf "$scratch"
done
if [ -n "$fail" ]; then
  echo "fuzz.sh: failures in:$fail" >&2
  exit 1
fi
echo "fuzz.sh: no failures"
exit 0
