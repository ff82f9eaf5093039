#!/bin/sh
# Runs every unit test (sanitized build, $1) and every CLI test (tests/cli/*.sh with $2/ldir),
# then prints "N passed, N failed" and, last, where a CI log's tail shows it, "failed: NAMES".
SANBUILD=${1:-build/asan}
BUILD=${2:-build}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$ROOT/tests/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
pass=0; fail=0; failed=""
for t in "$SANBUILD"/tests/test_*; do
  [ -x "$t" ] || continue
  case "$t" in *.d) continue;; esac
  name=$(basename "$t")
  if "$t"; then pass=$((pass+1)); else fail=$((fail+1)); failed="$failed $name"; fi
done
for t in "$ROOT"/tests/cli/*.sh; do
  [ -f "$t" ] || continue
  name=$(basename "$t" .sh)
  if LDIR="$ROOT/$BUILD/ldir" LDIR_ASAN="$ROOT/$SANBUILD/ldir" ROOT="$ROOT" sh "$t"; then
    echo "[ cli ] $name: ok"; pass=$((pass+1))
  else
    echo "[ cli ] $name: FAILED"; fail=$((fail+1)); failed="$failed $name"
  fi
done
echo "$pass passed, $fail failed"
[ -n "$failed" ] && echo "failed:$failed"
[ "$fail" -eq 0 ]
