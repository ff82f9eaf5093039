#!/bin/sh
# exact.sh: a frame whose camera is a captured view gives that view back (ldi.h "Exact inputs",
# frame.h step 2), capture -> prep -> render -> eval on mannequin_rods at its own rig:
# - frames 0-2 at sparse views 0, 7, 14 and frames 3-4 at dense-only views 3, 5: sparse (0-2) and
#   dense (0-4) within EXACT_DB over the truth's covered pixels (or identical), no holes, no wrong
#   surface; adaptive's figures are printed, its holes and wrong surface bounded;
# - the schedule: on a path through every dense view and between them, every frame on a view is
#   its own LDI's key (the --stats "key" field).
# Env: LDIR (optimised binary), ROOT (the tree).
set -u
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "exact.sh: $*" >&2; exit 1; }
EXACT_DB=40
S="$ROOT/scenes/mannequin_rods.scene"
D="$T/ds"
"$LDIR" --quiet capture "$S" -o "$D" || fail "capture failed"
"$LDIR" --quiet prep "$D" || fail "prep failed"
# the rig: radius 3, height 0.55, fov 30, 296x222, 128 views (2.8125 degrees), sparse every 7th
cat > "$T/views.path" <<'EOF'
res 296 222
fov 30
orbit radius 3 height 0.55 from 0 step 19.6875 frames 3
orbit radius 3 height 0.55 from 8.4375 step 5.625 frames 2
EOF
"$LDIR" --quiet truth "$S" "$T/views.path" -o "$T/truth/f.####.exr" || fail "truth failed"

# check.py JSON FIRST LAST MIN_DB MAX_HOLES MAX_WRONG: every frame FIRST..LAST within the bounds
cat > "$T/check.py" <<'EOF'
import json, sys
path, first, last, min_db, max_holes, max_wrong = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
frames = {f["frame"]: f for f in json.load(open(path))["frames"]}
bad = 0
for k in range(first, last + 1):
    f = frames[k]
    db = "identical" if f["identical_covered"] else "%.2f dB" % f["psnr_covered"]
    ok = (f["identical_covered"] or f["psnr_covered"] >= min_db) and f["holes"] <= max_holes and f["wrong_surface"] <= max_wrong
    print("  frame %d: %s, holes %.4f %%, wrong surface %.4f %%%s" % (k, db, 100 * f["holes"], 100 * f["wrong_surface"], "" if ok else "  FAIL"))
    bad += not ok
sys.exit(1 if bad else 0)
EOF
for m in sparse dense adaptive; do
  "$LDIR" --quiet render "$D" "$T/views.path" --mode $m -o "$T/$m/f.####.exr" || fail "$m render"
  "$LDIR" --quiet eval "$T/$m/f.####.exr" "$T/truth/f.####.exr" --json "$T/$m.json" >/dev/null || fail "$m eval"
  echo "exact.sh: $m at captured views"
  case $m in
    sparse) python3 "$T/check.py" "$T/$m.json" 0 2 $EXACT_DB 0 0 || fail "sparse does not give its views back" ;;
    dense) python3 "$T/check.py" "$T/$m.json" 0 4 $EXACT_DB 0 0 || fail "dense does not give its views back" ;;
    adaptive) python3 "$T/check.py" "$T/$m.json" 0 4 0 0.002 0.005 || fail "adaptive: holes or wrong surface at views" ;;
  esac
done

# eval --dataset: the angle to the nearest view of each set (frames 3-4: dense views 3, 5, whose
# nearest sparse views are 0 and 7: 8.4375 and 5.625 degrees)
"$LDIR" --quiet eval "$T/sparse/f.####.exr" "$T/truth/f.####.exr" --dataset "$D" --json "$T/ang.json" >/dev/null ||
  fail "eval --dataset"
python3 - "$T/ang.json" <<'PY' || fail "eval's angles to the nearest reference"
import json, sys
f = json.load(open(sys.argv[1]))["frames"]
want = [(0, 0), (0, 0), (0, 0), (0, 8.4375), (0, 5.625)]
for k, (d, s) in enumerate(want):
    assert abs(f[k]["ref_deg_dense"] - d) < 1e-3 and abs(f[k]["ref_deg_sparse"] - s) < 1e-3, (k, f[k])
PY
# the schedule: half a view spacing a frame, so every even frame is on a dense view
cat > "$T/half.path" <<'EOF'
res 296 222
fov 30
orbit radius 3 height 0.55 from 0 step 1.40625 frames 12
EOF
for m in dense adaptive; do
  "$LDIR" --quiet render "$D" "$T/half.path" --mode $m --discard --stats "$T/half-$m.jsonl" || fail "$m half path"
  for k in 0 2 4 6 8 10; do
    grep -q "\"frame\":$k,.*\"key\":$k," "$T/half-$m.jsonl" || fail "$m: frame $k (on a view) is not its own key"
  done
done
# sparse: only its own views are keys of their own (frame 0); a dense-only view is not forced
"$LDIR" --quiet render "$D" "$T/half.path" --mode sparse --discard --stats "$T/half-sparse.jsonl" || fail "sparse half path"
grep -q '"frame":0,.*"key":0,' "$T/half-sparse.jsonl" || fail "sparse: frame 0 (a sparse view) is not its own key"
echo "exact.sh: ok"
