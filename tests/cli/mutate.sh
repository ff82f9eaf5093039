#!/bin/sh
# mutate.sh: dataset-level mutations (issue 21 item 7, docs/robustness.md). A small dataset is
# captured and prepped, then each mutation is applied to a fresh copy of it: bit flips,
# truncation, swapped files and edited fields in the index (views.txt), a view EXR, the patch
# store, the lookup table and prep's index (adaptive/source.txt). Every render of a mutated copy,
# in each mode that reads the file (under the ASan binary when LDIR_ASAN is set), must either
# give frames identical to the clean dataset's, or exit 1 with a message that names a file of
# the dataset ("ldir: DATASET/FILE: ...") and leave no frame and no temporary file behind. A crash,
# a sanitizer report, another exit status or a hang (120 s) fails.
# Env: LDIR (optimised binary), LDIR_ASAN (optional), ROOT (the tree).
set -u
: "${LDIR:?set LDIR to the ldir binary}" "${ROOT:?set ROOT to the repository}"
BIN=${LDIR_ASAN:-$LDIR}
command -v idiff >/dev/null 2>&1 || { echo "mutate.sh: idiff (openimageio-tools) is needed" >&2; exit 1; }
command -v python3 >/dev/null 2>&1 || { echo "mutate.sh: python3 is needed" >&2; exit 1; }
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT INT TERM
fail() { echo "mutate.sh: $*" >&2; exit 1; }
P="$ROOT/paths/tiny.path"
SCENE="$ROOT/scenes/test_sphere.scene"
FRAMES=0-1
# a sanitizer report must not pass for "exit 1 with a message"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1}:exitcode=99"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}:exitcode=98"

"$LDIR" --quiet capture "$SCENE" -o "$T/ds" || fail "capture failed"
"$LDIR" --quiet prep "$T/ds" || fail "prep failed"
# the same rig, another scene: its files are swapped in
sed 's/radius 0.5 material check/radius 0.3 material check/' "$SCENE" > "$T/other.scene"
"$LDIR" --quiet capture "$T/other.scene" -o "$T/other" || fail "capture other"
"$LDIR" --quiet prep "$T/other" || fail "prep other"
for m in adaptive dense sparse splat; do
  "$BIN" --quiet render "$T/ds" "$P" --mode $m --frames $FRAMES -o "$T/clean/$m/f.####.exr" ||
    fail "clean $m render failed"
done

# mut.py OP FILE ARGS: flip SEED N (N random bits), trunc LEN (bytes; negative: from the end),
# crc (rewrite the index's checksum line after an edit, as a consistent forger would)
cat > "$T/mut.py" <<'EOF'
import random, sys, zlib
op, path = sys.argv[1], sys.argv[2]
b = bytearray(open(path, "rb").read())
if op == "flip":
    r = random.Random(int(sys.argv[3]))
    for _ in range(int(sys.argv[4])):
        k = r.randrange(len(b))
        b[k] ^= 1 << r.randrange(8)
elif op == "trunc":
    n = int(sys.argv[3])
    b = b[:n] if n >= 0 else b[:len(b) + n]
elif op == "crc":
    text = b.decode()
    body = text[:text.rindex("\nchecksum ") + 1]
    b = bytearray((body + "checksum %08x\n" % zlib.crc32(body.encode())).encode())
open(path, "wb").write(b)
EOF
mut() { python3 "$T/mut.py" "$@" || fail "mut.py $* failed"; }

nsame=0; nrefused=0
# check NAME MODES: render the mutated copy $T/m in each mode and judge the outcome
check() {
  name=$1
  for m in $2; do
    out="$T/out/$m"
    rm -rf "$T/out"
    timeout -s KILL 120 "$BIN" --quiet render "$T/m" "$P" --mode $m --frames $FRAMES -o "$out/f.####.exr" \
      > "$T/stdout" 2> "$T/err"
    rc=$?
    if grep -q -e "Sanitizer" -e "runtime error:" "$T/err"; then fail "$name, $m: sanitizer: $(cat "$T/err")"; fi
    case $rc in
      0)
        for f in "$T/clean/$m"/f.*.exr; do
          idiff -q -fail 0 -failpercent 0 -warn 0 "$f" "$out/$(basename "$f")" > /dev/null 2>&1 ||
            fail "$name, $m: exit 0 but $(basename "$f") differs from the clean render"
        done
        nsame=$((nsame + 1));;
      1)
        grep -q "^ldir: $T/m/[^ ]*: " "$T/err" || fail "$name, $m: exit 1 without a FILE: message naming a dataset file: $(cat "$T/err")"
        if [ -e "$out" ] && [ -n "$(ls -A "$out")" ]; then fail "$name, $m: failed but left $(ls -A "$out")"; fi
        nrefused=$((nrefused + 1));;
      *) fail "$name, $m: exit $rc: $(cat "$T/err")";;
    esac
  done
}
# fresh: a clean copy of the dataset at $T/m
nmut=0
fresh() { rm -rf "$T/m" && cp -r "$T/ds" "$T/m" || fail "copy"; nmut=$((nmut + 1)); }

ALL="adaptive dense sparse splat"
V0="$T/m/dense/0000.exr"          # a sparse view (every mode but adaptive reads it)
V1="$T/m/dense/0001.exr"          # a dense view (dense mode reads it)
ST="$T/m/adaptive/patches.bin"
LU="$T/m/adaptive/lookup.bin"
SRC="$T/m/adaptive/source.txt"

# --- the index -------------------------------------------------------------------------------
for s in 1 2 3 4 5 6; do fresh; mut flip "$T/m/views.txt" $s 1; check "views.txt flip $s" "$ALL"; done
fresh; mut flip "$T/m/views.txt" 7 40; check "views.txt 40 flips" "$ALL"
fresh; mut trunc "$T/m/views.txt" 200; check "views.txt cut at 200" "$ALL"
fresh; mut trunc "$T/m/views.txt" -1; check "views.txt without its last newline" "$ALL"
fresh; mut trunc "$T/m/views.txt" -30; check "views.txt cut in its checksum line" "$ALL"
fresh; sed -i 's/^view 1 dense 0 22.5 64 48 [0-9.]*/view 1 dense 0 22.5 64 48 100/' "$T/m/views.txt"; check "focal length" "$ALL"
fresh; sed -i 's/^view 1 dense 0 22.5 /view 1 dense 0 23.5 /' "$T/m/views.txt"; check "azimuth" "$ALL"
fresh; sed -i 's/^view 1 dense 0 22.5 /view 1 dense 0 80 /' "$T/m/views.txt"; mut crc "$T/m/views.txt"; check "azimuth, index checksum forged" "$ALL"
fresh; sed -i 's/^view 4 sparse /view 4 dense /' "$T/m/views.txt"; check "sparse flag cleared" "$ALL"
fresh; sed -i 's/^view 1 dense /view 1 sparse /' "$T/m/views.txt"; check "sparse flag added" "$ALL"
# sparse_every 2 with its flags and the index's checksum made again: a consistent index of another
# sparse set, which the view modes render as such (a CRC is no signature); adaptive/ was prepped
# with the old sets and refuses it
fresh; sed -i 's/^circle 0 3 0.5 16 4/circle 0 3 0.5 16 2/; s/^view \([0-9]*[02468]\) dense /view \1 sparse /' "$T/m/views.txt"
mut crc "$T/m/views.txt"; check "sparse_every 2 and its flags, index checksum forged" "adaptive"
grep -q "view 2 (dense/0002.exr) is sparse in views.txt, prep read it as dense" "$T/err" || fail "forged sparse set: $(cat "$T/err")"
fresh; sed -i 's|dense/0002.exr|dense/0001.exr|' "$T/m/views.txt"; check "two views name one EXR" "$ALL"
fresh; sed -i 's|dense/0002.exr \([0-9a-f]*\)$|dense/0002.exr 00000000|' "$T/m/views.txt"; check "a view's CRC" "$ALL"
fresh; sed -i 's/^checksum .*/checksum 00000000/' "$T/m/views.txt"; check "the index's checksum" "$ALL"
fresh; sed -i 's/^circles 1/# an added comment\ncircles 1/' "$T/m/views.txt"; check "a comment added" "$ALL"
fresh; cp "$T/other/views.txt" "$T/m/views.txt"; check "views.txt of the other scene" "$ALL"
fresh; printf '' > "$T/m/views.txt"; check "views.txt empty" "dense"

# --- a view ----------------------------------------------------------------------------------
for s in 1 2 3; do fresh; mut flip "$V0" $s 1; check "view 0 flip $s" "$ALL"; done
fresh; mut flip "$V1" 4 1; check "view 1 flip" "dense sparse"
fresh; mut flip "$V0" 5 64; check "view 0 64 flips" "dense sparse"
fresh; mut trunc "$V0" 2000; check "view 0 cut to 2000 bytes" "$ALL"
fresh; mut trunc "$V1" -1; check "view 1 one byte short" "dense"
fresh; cp "$V0" "$T/swap" && cp "$T/m/dense/0004.exr" "$V0" && cp "$T/swap" "$T/m/dense/0004.exr"; check "views 0 and 4 swapped" "$ALL"
fresh; cp "$T/other/dense/0001.exr" "$V1"; check "view 1 of the other scene" "dense"
fresh; cp "$T/other/dense/0000.exr" "$V0"; check "view 0 of the other scene" "$ALL"

# --- the patch store, the lookup table, prep's index -----------------------------------------
for s in 1 2 3 4; do fresh; mut flip "$ST" $s 1; check "patches.bin flip $s" "adaptive"; done
fresh; mut trunc "$ST" -64; check "patches.bin without its last record" "adaptive"
fresh; mut trunc "$ST" 0; check "patches.bin empty" "adaptive"
fresh; cp "$T/other/adaptive/patches.bin" "$ST"; check "patches.bin of the other scene" "adaptive"
for s in 1 2 3; do fresh; mut flip "$LU" $s 1; check "lookup.bin flip $s" "adaptive"; done
fresh; mut trunc "$LU" -8; check "lookup.bin cut short" "adaptive"
fresh; cp "$T/other/adaptive/lookup.bin" "$LU"; check "lookup.bin of the other scene" "adaptive"
fresh; cp "$LU" "$T/swap" && cp "$ST" "$LU" && cp "$T/swap" "$ST"; check "patches.bin and lookup.bin swapped" "adaptive"
for s in 1 2 3; do fresh; mut flip "$SRC" $s 1; check "source.txt flip $s" "adaptive"; done
fresh; sed -i 's/^view 4 sparse /view 4 dense /' "$SRC"; check "source.txt: a sparse flag" "adaptive"
fresh; mut trunc "$SRC" -20; check "source.txt cut short" "adaptive"
fresh; cp "$T/other/adaptive/source.txt" "$SRC"; check "source.txt of the other scene" "adaptive"
fresh; rm -rf "$T/m/adaptive" && cp -r "$T/other/adaptive" "$T/m/adaptive"; check "adaptive/ of the other scene" "adaptive"
fresh; rm "$SRC"; check "source.txt removed (an older ldir's adaptive/)" "adaptive"

# the mutations must have exercised both outcomes
[ "$nrefused" -ge 60 ] || fail "only $nrefused refusals"
[ "$nsame" -ge 5 ] || fail "only $nsame identical renders"
echo "mutate.sh: ok ($nmut mutations: $nrefused renders refused, $nsame rendered identically)"
