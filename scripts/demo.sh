#!/bin/sh
# make demo: capture the default scene, prep it (adaptive sampling), render the default path in
# adaptive mode into out/demo/adaptive/ (EXR + PNG) with its ground truth, and a contact sheet
# out/demo/contact.png (ldir sheet): one frame in truth, adaptive, sparse, splat, dense and mesh
# mode, labelled with PSNR and holes, each over its hole map.
set -e
LDIR=${1:-build/ldir}
SCENE=scenes/mannequin_rods.scene
PATHF=paths/orbit.path
FRAME=${DEMO_FRAME:-20}   # the contact sheet's frame
OUT=out/demo
mkdir -p "$OUT"
echo "demo: capturing $SCENE into $OUT/dataset" >&2
"$LDIR" capture "$SCENE" -o "$OUT/dataset" --force
echo "demo: prep (adaptive sampling) into $OUT/dataset/adaptive" >&2
"$LDIR" prep "$OUT/dataset"
echo "demo: adaptive render along $PATHF into $OUT/adaptive/f.####.exr and .png" >&2
"$LDIR" render "$OUT/dataset" "$PATHF" -o "$OUT/adaptive/f.####.exr" --stats "$OUT/adaptive.jsonl"
"$LDIR" render "$OUT/dataset" "$PATHF" -o "$OUT/adaptive/f.####.png"
echo "demo: ground truth along $PATHF into $OUT/truth.####.png and .exr" >&2
"$LDIR" truth "$SCENE" "$PATHF" -o "$OUT/truth.####.exr"
"$LDIR" truth "$SCENE" "$PATHF" -o "$OUT/truth.####.png"
"$LDIR" eval "$OUT/adaptive/f.####.exr" "$OUT/truth.####.exr" --json "$OUT/eval_adaptive.json" | tail -n 8

# contact sheet (ldir sheet): truth, adaptive, sparse, splat, dense, mesh, each labelled with its
# PSNR and holes over its hole map (red only where the truth has a surface)
F=$(printf '%04d' "$FRAME")
sheet="adaptive=$OUT/adaptive/f.$F.exr"
for m in sparse splat dense mesh; do
  if "$LDIR" --quiet render "$OUT/dataset" "$PATHF" --mode "$m" --frames "$FRAME" \
       -o "$OUT/modes/$m.####.exr"; then
    sheet="$sheet $m=$OUT/modes/$m.$F.exr"
  else
    echo "demo: mode $m failed; left out of the contact sheet" >&2
  fi
done
# shellcheck disable=SC2086
"$LDIR" sheet -o "$OUT/contact.png" "$OUT/truth.$F.exr" $sheet
echo "demo: contact sheet $OUT/contact.png (frame $FRAME: truth, then" \
     "$(echo "$sheet" | tr ' ' '\n' | sed 's|=.*||' | tr '\n' ' ')); under each frame its hole map" >&2
echo "demo: frames in $OUT/" >&2
