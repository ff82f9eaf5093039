#!/bin/sh
# bench.sh: `ldir bench --quick` end to end on the test sphere: report.md with the Table 5.1 header
# and a row per attribute, a column per mode, the thesis's figures, sweeps, growth fits; every image
# it references exists (SVGs well-formed); the machine line with load averages; ratio rows; the
# growth section says its frames are consecutive; the both-cores section (prep and render with 1
# and 2 threads, identical outputs); a labelled contact sheet; `ldir eval --dataset` reports
# completeness; the bench's frames equal `ldir render`'s; usage errors.
# Env: LDIR = the optimised ldir binary, ROOT = the repository.
set -u
: "${LDIR:?LDIR must name the ldir binary}"
: "${ROOT:?ROOT must name the repository}"
T=$(mktemp -d "${TMPDIR:-/tmp}/ldir_cli_bench.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT INT TERM
fail() { echo "bench.sh: $*"; exit 1; }

"$LDIR" --quiet bench "$ROOT/scenes/test_sphere.scene" "$ROOT/paths/tiny.path" -o "$T/b" --quick \
  || fail "bench --quick failed"
R="$T/b/report.md"
[ -s "$R" ] || fail "no report.md"
grep -q '^| attribute | adaptive | sparse | sparse + splatting | dense | mesh |$' "$R" ||
  fail "no Table 5.1 header with every mode"
for row in 'input data size' 'frame rate' 'reference view selection' 'splatting' 'holes' \
           'PSNR covered' 'wrong surface' 'completeness of its input set'; do
  n=$(grep -c "^| $row" "$R")
  [ "$n" -ge 1 ] || fail "Table 5.1 lacks the row '$row'"
done
# every row of the table has a cell per mode (6 cells + 2 borders = 7 bars)
awk '/^\| attribute/ {t=1} t && /^$/ {exit} t && /^\|/ { if (gsub(/\|/, "|") != 7) { print; bad=1 } }
     END { exit bad }' "$R" || fail "a Table 5.1 row does not have a cell per mode"
# the lookup's share of the store, adaptive only (prep/lookup.h: listed / store_patches per LDI)
grep -q "^| lookup: mean share of the store's patches listed per LDI | [0-9.]* % | n/a | n/a | n/a | n/a |$" "$R" ||
  fail "no lookup share row (adaptive a percentage, the others n/a)"
grep -q 'Pentium 4, 1.6 GHz' "$R" || fail "thesis figures not labelled"
grep -q '97.3 MB' "$R" && grep -q '15.3 fps' "$R" || fail "thesis figures missing"
grep -q 'frame rate adaptive / dense' "$R" || fail "no ratios"
grep -q '^Machine: \*\*.*cores online; run from .* to .*Load average (1, 5, 15 min) at the start [0-9.]*, [0-9.]*, [0-9.]*; at the end [0-9.]*, [0-9.]*, [0-9.]*\.' "$R" ||
  fail "machine line lacks model, cores, dates or load averages: $(grep '^Machine' "$R")"
grep -q '^| median frame time / adaptive.s | 1.00× |' "$R" && grep -q '^| input data size / adaptive.s | 1.00× |' "$R" ||
  fail "no ratio rows in Table 5.1"
grep -q 'time / sparse.s default' "$R" || fail "sweeps lack the time ratio column"
grep -q 'consecutive and in order' "$R" && grep -q 'LDI built for [0-9]* of [0-9]* frames' "$R" ||
  fail "growth section does not say it times consecutive frames"

# the HD target's own capture (--quick: twice the frame size, 128x96 here), every mode of it timed
grep -q '^## At 128x96 from a capture at that size$' "$R" || fail "no section for the capture at the HD size"
grep -q '^The scene.s rig captured again at 128x96 ([0-9]* views: capture [0-9.]* s, prep [0-9.]* s)' "$R" ||
  fail "the HD section does not say what it captured"
for m in adaptive sparse 'sparse + splatting'; do
  grep -q "^| $m | [0-9.]* ms ([0-9.]*–[0-9.]*); mean [0-9.]* ms | [0-9.]* fps | [0-9.]* fps | [0-9]* / 4 | [0-9.]*× |\$" "$R" ||
    fail "HD row for $m missing: $(grep "^| $m |" "$R" | tail -1)"
done

# both cores: prep and every LDI mode with 1 and 2 threads, a speed-up, identical outputs
grep -q '^## PSNR against the angle to the nearest reference$' "$R" &&
  grep -q '^| [0-9.]*-[0-9.]* | [0-9.]* ([0-9]*) |' "$R" && [ -s "$T/b/plots/psnr_angle.svg" ] ||
  fail "no PSNR against the angle to the nearest reference (section, a bin row, plot)"
grep -q '^## Both cores: 2 threads against 1$' "$R" || fail "no both-cores section"
grep -q '^| prep (prep_opts.threads) | [0-9]* views | [0-9.]* s | [0-9.]* s | [0-9.]*× | yes (patches.bin, lookup.bin byte for byte) |$' "$R" ||
  fail "prep threads row missing or outputs differ: $(grep '^| prep (prep' "$R")"
for m in adaptive sparse dense; do
  grep -q "^| render $m | 4 frames | [0-9.]* s | [0-9.]* s | [0-9.]*× | yes (every frame's R G B A Z bit for bit) |\$" "$R" ||
    fail "render $m threads row missing or frames differ: $(grep "^| render $m |" "$R")"
done
grep -q '^Each task run [0-9]* times* with 1 thread and [0-9]* times* with 2, interleaved.*Load average (1, 5, 15 min) at the start of this section [0-9.]*' "$R" ||
  fail "both-cores section lacks its load averages"
grep -q '^\*\*sparse spacing\*\*' "$R" && grep -q '^\*\*window\*\*' "$R" && grep -q '^\*\*dense count\*\*' "$R" &&
  grep -q '^\*\*adaptive prep\*\*' "$R" || fail "a sweep is missing"
grep -q '^| capture (s) | dense views |' "$R" && grep -q '^| prep (s) | dense views |' "$R" ||
  fail "no growth rows for capture and prep"
grep -q '^| render sparse (ms/frame) | output pixels | .*| [-0-9.]* ([0-9.]*) |$' "$R" ||
  fail "no fitted growth of render time against resolution"
# the measured modes: sparse and dense exist in every build; a mode marked n/a says why
grep '^| frame rate' "$R" | awk -F'|' '{ exit !($4 ~ /ms/ && $6 ~ /ms/) }' ||
  fail "sparse or dense has no frame time"
if grep '^| frame rate' "$R" | grep -q 'n/a'; then
  grep -q '^¹ not measured: ' "$R" || fail "an n/a mode without its reason"
fi

# every image the report references exists; SVGs parse
refs=$(sed -n 's/.*](\([^)]*\)).*/\1/p' "$R"; grep -o '](img/[^)]*)' "$R" | sed 's/](\(.*\))/\1/')
[ -n "$refs" ] || fail "no images referenced"
for f in $refs; do [ -s "$T/b/$f" ] || fail "referenced image $f missing"; done
grep -q 'img/sheet.png' "$R" || fail "no contact sheet"
grep -q 'Each column is labelled' "$R" || fail "contact sheet not labelled"
if command -v python3 >/dev/null 2>&1; then
  # tiny.path frames are 64x48: two rows of frames and three gaps are 108 rows; the labels add more
  python3 -c 'import struct, sys
d = open(sys.argv[1], "rb").read(24)
w, h = struct.unpack(">II", d[16:24])
sys.exit(0 if d[:8] == b"\x89PNG\r\n\x1a\n" and h > 2 * 48 + 3 * 4 and (w - 4) % (64 + 4) == 0 else 1)' "$T/b/img/sheet.png" ||
    fail "sheet.png has no label strip (or the wrong size)"
fi
for s in "$T"/b/plots/*.svg; do
  head -c 5 "$s" | grep -q '<?xml' || fail "$s is not XML"
  tail -n 1 "$s" | grep -q '</svg>' || fail "$s does not end with </svg>"
  if command -v python3 >/dev/null 2>&1; then
    python3 -c 'import sys, xml.dom.minidom as m; m.parse(sys.argv[1])' "$s" || fail "$s does not parse"
  fi
done

# completeness in ldir eval: the bench's truth (with P.*) against its dataset
"$LDIR" --quiet render "$T/b/data/ds" "$ROOT/paths/tiny.path" -o "$T/r/r.####.exr" --mode sparse \
  > /dev/null || fail "render failed"
"$LDIR" --quiet eval "$T/r/r.####.exr" "$T/b/data/truth/t.####.exr" --dataset "$T/b/data/ds" \
  --json "$T/e.json" > "$T/e.txt" || fail "eval --dataset failed"
grep -q '^completeness (.*): dense 1.00000, sparse .*, adaptive [0-9.]*$' "$T/e.txt" ||
  fail "eval table lacks completeness: $(grep completeness "$T/e.txt")"
grep -q '"completeness":{"voxel_m":' "$T/e.json" && grep -q '"adaptive":{"share":' "$T/e.json" ||
  fail "eval JSON lacks completeness"
# truth PNGs have no positions: completeness refuses them, naming the frame
"$LDIR" --quiet truth "$ROOT/scenes/test_sphere.scene" "$ROOT/paths/tiny.path" -o "$T/p/t.####.png" ||
  fail "truth png failed"
"$LDIR" --quiet render "$T/b/data/ds" "$ROOT/paths/tiny.path" -o "$T/rp/r.####.png" --mode sparse \
  > /dev/null || fail "render png failed"
"$LDIR" --quiet eval "$T/rp/r.####.png" "$T/p/t.####.png" --dataset "$T/b/data/ds" 2> "$T/err" >/dev/null
rc=$?
[ "$rc" -eq 1 ] || fail "eval --dataset with PNG truth: exit $rc, want 1"
grep -q 't.0000.png: no channel' "$T/err" || fail "unclear error: $(cat "$T/err")"

# the bench's frames are `ldir render`'s (one runner, render/run.h): the contact sheet's frame of
# every LDI mode (frame 2, the middle of the 4 measured) equals that frame rendered alone by
# `ldir render` from the bench's dataset, and differs from its neighbour
for m in adaptive sparse splat dense; do
  for k in 1 2; do
    "$LDIR" --quiet render "$T/b/data/ds" "$ROOT/paths/tiny.path" --mode $m --frames $k \
      -o "$T/same/$m.####.png" > /dev/null || fail "render $m --frames $k failed"
  done
  idiff -q -fail 0 "$T/b/img/$m.png" "$T/same/$m.0002.png" > /dev/null ||
    fail "bench and render give different frames (mode $m)"
  idiff -q -fail 0 "$T/b/img/$m.png" "$T/same/$m.0001.png" > /dev/null 2>&1 &&
    fail "the comparison cannot tell frames apart (mode $m)"
done
# the derived scenes (views_*.scene, hd.scene) are the scene written by the scene module: they
# read back as scenes (the captures above used them), every rig at the HD size
grep -q '^rig circle .* res 128 96 dense 16 ' "$T/b/data/hd.scene" || fail "hd.scene: $(grep rig "$T/b/data/hd.scene")"
grep -q '^rig circle .* res 64 48 dense 8 ' "$T/b/data/views_1_2.scene" ||
  fail "views_1_2.scene: $(grep rig "$T/b/data/views_1_2.scene")"

# usage
"$LDIR" bench "$ROOT/scenes/test_sphere.scene" 2>/dev/null; rc=$?
[ "$rc" -eq 2 ] || fail "bench without PATH: exit $rc, want 2"
"$LDIR" bench "$ROOT/scenes/test_sphere.scene" "$ROOT/paths/tiny.path" 2>/dev/null; rc=$?
[ "$rc" -eq 2 ] || fail "bench without -o: exit $rc, want 2"
"$LDIR" bench --help | grep -q '^usage: ldir bench' || fail "bench --help"
"$LDIR" --quiet bench "$T/none.scene" "$ROOT/paths/tiny.path" -o "$T/x" 2>/dev/null; rc=$?
[ "$rc" -eq 1 ] || fail "bench with a missing scene: exit $rc, want 1"
exit 0
