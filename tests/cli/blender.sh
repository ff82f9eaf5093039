#!/bin/sh
# blender.sh: a turntable, an off-circle path and a walk rendered by Blender itself
# (tests/fixtures/blender, made by scripts/blender_turntable.py; docs/import.md): the
# transforms.json turntable imports onto one circle, and the path's cameras, read from their
# own transforms.json in Blender's world, render in every mode close to Blender's frames. The
# floors are the measured means less a margin (the fixture is fixed, so the figures are too:
# a drop means ldir changed); every mode's figures are printed.
set -u
: "${LDIR:?set LDIR to the ldir binary}" "${ROOT:?set ROOT to the repository}"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT INT TERM
fail() { echo "blender.sh: $*" >&2; exit 1; }
FX="$ROOT/tests/fixtures/blender"

"$LDIR" import "$FX/turntable" -o "$T/ds" > "$T/out" || fail "import failed"
grep -q "imported 24 views on 1 circle" "$T/out" && grep -q "radius 3, height 0.6, 24 views" "$T/out" \
  || fail "import report: $(cat "$T/out")"
"$LDIR" --quiet prep "$T/ds" || fail "prep failed"
# mode, PSNR floor over the covered pixels (dB, mean over the 8 frames), holes ceiling (mean)
for spec in "sparse 27 0.02" "dense 28.5 0.004" "splat 27.5 0.015" "adaptive 28.5 0.006" "mesh 25 0.07"; do
  set -- $spec
  "$LDIR" --quiet render "$T/ds" "$FX/path/cams.json" --mode "$1" -o "$T/r/$1.####.exr" || fail "render $1"
  "$LDIR" eval "$T/r/$1.####.exr" "$FX/path/truth/####.exr" > "$T/eval.txt" 2>&1 || fail "eval $1"
  awk -v m="$1" -v pmin="$2" -v hmax="$3" '$1 == "psnr_covered" && NF == 6 { p = $2 } $1 == "holes" && NF == 6 { h = $2 }
    END { printf("blender.sh: %-8s psnr_covered %.2f dB (floor %s), holes %.4f (ceiling %s)\n", m, p, pmin, h, hmax)
          if (p == "" || h == "" || p + 0 < pmin + 0 || h + 0 > hmax + 0) exit 1 }' "$T/eval.txt" \
    || fail "$1 against Blender's frames: $(tail -n 12 "$T/eval.txt")"
done
# the walk in ldir's coordinates (scripts/blender_walk.path), rendered by Blender in its own
# world through ldir path --to transforms --dataset: the source transform puts ldir's frames
# where Blender's are
for spec in "dense 32 0.006" "adaptive 30 0.012"; do
  set -- $spec
  "$LDIR" --quiet render "$T/ds" "$FX/walk/walk.path" --mode "$1" -o "$T/w/$1.####.exr" || fail "render walk $1"
  "$LDIR" eval "$T/w/$1.####.exr" "$FX/walk/truth/####.exr" > "$T/eval.txt" 2>&1 || fail "eval walk $1"
  awk -v m="walk $1" -v pmin="$2" -v hmax="$3" '$1 == "psnr_covered" && NF == 6 { p = $2 } $1 == "holes" && NF == 6 { h = $2 }
    END { printf("blender.sh: %-13s psnr_covered %.2f dB (floor %s), holes %.4f (ceiling %s)\n", m, p, pmin, h, hmax)
          if (p == "" || h == "" || p + 0 < pmin + 0 || h + 0 > hmax + 0) exit 1 }' "$T/eval.txt" \
    || fail "walk $1 against Blender's frames: $(tail -n 12 "$T/eval.txt")"
done
exit 0
