#!/bin/sh
# capture.sh: `ldir capture`, `ldir import`, `ldir truth` end to end on the tiny sphere scene:
# the files a dataset holds, views.txt's shape, frame patterns, and the error exits (a failed or
# interrupted capture leaves no dataset and no temporary folder).
set -u
: "${LDIR:?set LDIR to the ldir binary}" "${ROOT:?set ROOT to the repository}"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT INT TERM
fail() { echo "capture.sh: $*" >&2; exit 1; }
SCENE="$ROOT/scenes/test_sphere.scene"

# --- capture + export -------------------------------------------------------------------------
"$LDIR" --quiet capture "$SCENE" -o "$T/ds" --export-rangemap "$T/rm" || fail "capture failed"
[ -f "$T/ds/views.txt" ] || fail "no views.txt"
cmp -s "$SCENE" "$T/ds/scene.scene" || fail "scene.scene is not a byte copy"
[ "$(head -n 1 "$T/ds/views.txt")" = "ldir-views 2" ] || fail "bad views.txt header"
dense=$(sed -n 's/^rig .* dense \([0-9]*\).*/\1/p' "$SCENE")
every=$(sed -n 's/^rig .* sparse_every \([0-9]*\).*/\1/p' "$SCENE")
nview=$(grep -c '^view ' "$T/ds/views.txt")
nsparse=$(grep -c '^view [0-9]* sparse ' "$T/ds/views.txt")
[ "$nview" -eq "$dense" ] || fail "$nview view lines, scene has dense $dense"
[ "$nsparse" -eq $(( (dense + every - 1) / every )) ] || fail "$nsparse sparse views"
grep -q "^views $dense\$" "$T/ds/views.txt" || fail "no 'views $dense' line"
nexr=$(ls "$T/ds/dense" | grep -c '^[0-9][0-9][0-9][0-9]\.exr$')
[ "$nexr" -eq "$dense" ] || fail "$nexr EXR files"
last=$(printf '%04d' $((dense - 1)))
[ -f "$T/ds/dense/$last.exr" ] || fail "no dense/$last.exr"
# every view line has 29 tokens and ends with its own file and that file's CRC-32; the last line
# is the index's own checksum
awk '/^view /{ if (NF != 29 || $(NF - 1) != sprintf("dense/%04d.exr", $2) || length($NF) != 8 || $NF !~ /^[0-9a-f]+$/) exit 1 }' \
  "$T/ds/views.txt" || fail "malformed view line"
tail -n 1 "$T/ds/views.txt" | grep -qE '^checksum [0-9a-f]{8}$' || fail "views.txt does not end with its checksum"
for k in 0 $((dense - 1)); do  # zlib's CRC-32 of the file (through python; cksum(1)'s CRC is another)
  f=$(printf 'dense/%04d.exr' $k)
  want=$(awk -v f="$f" '$1 == "view" && $(NF - 1) == f { print $NF }' "$T/ds/views.txt")
  have=$(python3 -c 'import sys, zlib; print("%08x" % zlib.crc32(open(sys.argv[1], "rb").read()))' "$T/ds/$f")
  [ "$want" = "$have" ] || fail "$f: views.txt says $want, the file's CRC-32 is $have"
done
[ -f "$T/rm/poses.txt" ] && [ -f "$T/rm/0000.ppm" ] && [ -f "$T/rm/$last.txt" ] || fail "export incomplete"
[ "$(head -c 2 "$T/rm/0000.ppm")" = "P6" ] || fail "ppm is not P6"
[ "$(head -n 1 "$T/rm/0000.txt")" = "ldir-rangemap 1" ] || fail "bad range map header"

# --- an existing dataset is kept without --force, replaced with it ----------------------------
"$LDIR" --quiet capture "$SCENE" -o "$T/ds" 2>"$T/err"; rc=$?
[ "$rc" -eq 1 ] || fail "capture over an existing dataset: exit $rc, want 1"
grep -q -- "--force" "$T/err" || fail "no --force hint"
"$LDIR" --quiet capture "$SCENE" -o "$T/ds" --force || fail "--force failed"

# --- import the range maps back ---------------------------------------------------------------
"$LDIR" --quiet import "$T/rm" -o "$T/imp" --scene "$SCENE" || fail "import failed"
[ "$(grep -c '^view ' "$T/imp/views.txt")" -eq "$dense" ] || fail "import view count"
cmp -s "$SCENE" "$T/imp/scene.scene" || fail "import scene copy"
rm "$T/rm/0003.txt"
"$LDIR" --quiet import "$T/rm" -o "$T/imp2" 2>"$T/err"; rc=$?
[ "$rc" -eq 1 ] || fail "import with a missing range map: exit $rc"
grep -q "0003.txt" "$T/err" || fail "import error does not name the file"
[ ! -e "$T/imp2" ] || fail "partial import left behind"

# --- truth with a pattern ---------------------------------------------------------------------
"$LDIR" --quiet truth "$SCENE" "$ROOT/paths/tiny.path" -o "$T/t/f.###.png" --frames 1-2 \
  || fail "truth failed"
[ -f "$T/t/f.001.png" ] && [ -f "$T/t/f.002.png" ] || fail "truth frames missing"
[ ! -e "$T/t/f.000.png" ] && [ ! -e "$T/t/f.003.png" ] || fail "frames outside --frames"
"$LDIR" --quiet truth "$SCENE" "$ROOT/paths/tiny.path" -o "$T/te/f.####.exr" --res 32x24 \
  || fail "truth exr failed"
[ "$(ls "$T/te" | grep -c '^f\.[0-9][0-9][0-9][0-9]\.exr$')" -eq 4 ] || fail "truth exr count"
"$LDIR" truth "$SCENE" "$ROOT/paths/tiny.path" -o "$T/x.exr" --frames 3-9 2>/dev/null; rc=$?
[ "$rc" -eq 1 ] || fail "frames out of range: exit $rc"

# --- error exits ------------------------------------------------------------------------------
"$LDIR" capture "$T/nosuch.scene" -o "$T/n" 2>"$T/err"; rc=$?
[ "$rc" -eq 1 ] || fail "missing scene: exit $rc, want 1"
grep -q "^ldir: .*nosuch.scene" "$T/err" || fail "missing scene message: $(cat "$T/err")"
"$LDIR" capture --bogus "$SCENE" -o "$T/n" 2>/dev/null; rc=$?
[ "$rc" -eq 2 ] || fail "unknown flag: exit $rc, want 2"
"$LDIR" capture "$SCENE" 2>/dev/null; rc=$?
[ "$rc" -eq 2 ] || fail "missing -o: exit $rc, want 2"
"$LDIR" capture "$SCENE" -o 2>/dev/null; rc=$?
[ "$rc" -eq 2 ] || fail "-o without value: exit $rc, want 2"
"$LDIR" truth "$SCENE" 2>/dev/null; rc=$?
[ "$rc" -eq 2 ] || fail "truth without PATH: exit $rc, want 2"
"$LDIR" capture --help | grep -q "usage: ldir capture" || fail "capture --help"
"$LDIR" import --help >/dev/null || fail "import --help"
"$LDIR" truth --help >/dev/null || fail "truth --help"

# --- failures leave no dataset and no temporary folder ----------------------------------------
printf 'name bad\nsphere center 0 0 0 radius 1 material nope\n' > "$T/bad.scene"
"$LDIR" capture "$T/bad.scene" -o "$T/bad" 2>"$T/err"; rc=$?
[ "$rc" -eq 1 ] || fail "bad scene: exit $rc"
grep -q "bad.scene:2:" "$T/err" || fail "bad scene message: $(cat "$T/err")"
: > "$T/afile"
"$LDIR" capture "$SCENE" -o "$T/half" --export-rangemap "$T/afile/sub" 2>/dev/null; rc=$?
[ "$rc" -eq 1 ] || fail "unwritable export: exit $rc"
[ ! -e "$T/bad" ] && [ ! -e "$T/half" ] || fail "partial dataset left behind"
ls -a "$T" | grep -q '\.tmp' && fail "temporary folder left behind: $(ls -a "$T")"
# interrupted: SIGINT during a longer capture
"$LDIR" --quiet capture "$ROOT/scenes/mannequin_rods.scene" -o "$T/big" 2>/dev/null &
pid=$!
# as soon as it has started writing (its temporary folder exists), not after a fixed time: on a
# quiet machine the whole capture takes about a second
n=0
while [ $n -lt 400 ] && ! ls -a "$T" | grep -q '\.tmp'; do sleep 0.025; n=$((n+1)); done
kill -INT "$pid" 2>/dev/null
wait "$pid"; rc=$?
[ "$rc" -ne 0 ] || fail "interrupted capture exited 0"
[ ! -e "$T/big" ] || fail "interrupted capture left a dataset"
ls -a "$T" | grep -q '\.tmp' && fail "interrupted capture left a temporary folder"
exit 0
