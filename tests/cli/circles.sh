#!/bin/sh
# circles.sh: concentric sampling circles (thesis 3.5.2) end to end. mannequin_rods captured on
# two and on three circles (r 3.4 at 160x120, 5.5 at 128x96, 7 at 96x72) and on each circle
# alone; every dataset prepped and rendered in adaptive mode along orbits at the inner circle,
# between circles and beyond the outer one. At each orbit the multi-circle render has no more
# holes than the dataset of the nearest circle alone (within HOLE_REL and HOLE_ABS: the datasets'
# patch sets differ), and beyond the outer circle at most MAX_BEYOND holes (before every circle's
# inner tables were queried too, 80-98 %). Env: LDIR (optimised binary), ROOT (the tree).
set -u
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "circles.sh: $*" >&2; exit 1; }
HOLE_REL=1.25
HOLE_ABS=0.002
MAX_BEYOND=0.01
R1="rig circle radius 3.4 height 0.55 fov 30 res 160 120 dense 128 sparse_every 7"
R2="rig circle radius 5.5 height 0.6 fov 30 res 128 96 dense 128 sparse_every 7"
R3="rig circle radius 7 height 0.7 fov 30 res 96 72 dense 96 sparse_every 6"
scene() { # NAME RIG...: mannequin_rods on these rigs, walk 3.4 .. 9
  n=$1; shift
  sed -e '/^rig circle/d' -e 's/^walk .*/walk inner 3.4 outer 9 ymin 0 ymax 1.2/' \
    "$ROOT/scenes/mannequin_rods.scene" > "$T/$n.scene" || fail "scene $n"
  for r in "$@"; do echo "$r" >> "$T/$n.scene"; done
  "$LDIR" --quiet capture "$T/$n.scene" -o "$T/$n" || fail "capture $n"
  "$LDIR" --quiet prep "$T/$n" || fail "prep $n"
}
scene c1 "$R1"
scene c2 "$R2"
scene c3 "$R3"
scene c12 "$R1" "$R2"
scene c123 "$R1" "$R2" "$R3"
# orbits of 6 frames at r 3.4 (inner circle), 4.5 (between, nearer 5.5), 6.2 (between, nearer 5.5
# or 7), 8 (beyond the outer circle, nearer 7)
cat > "$T/ring.path" <<'EOF'
res 160 120
fov 30
orbit radius 3.4 height 0.55 from 0 step 60 frames 6
orbit radius 4.5 height 0.6 from 15 step 60 frames 6
orbit radius 6.2 height 0.6 from 5 step 60 frames 6
orbit radius 8 height 0.7 from 10 step 60 frames 6
EOF
"$LDIR" --quiet truth "$T/c1.scene" "$T/ring.path" -o "$T/truth/f.####.exr" || fail "truth"
for s in c1 c2 c3 c12 c123; do
  "$LDIR" --quiet render "$T/$s" "$T/ring.path" -o "$T/r$s/f.####.exr" || fail "render $s"
  "$LDIR" --quiet eval "$T/r$s/f.####.exr" "$T/truth/f.####.exr" --json "$T/$s.json" >/dev/null || fail "eval $s"
done
# check.py: mean holes per orbit; MULTI against the nearest single circle's dataset per orbit
cat > "$T/check.py" <<'EOF'
import json, sys
d, multi, nearest = sys.argv[1], sys.argv[2], sys.argv[3].split(",")
rel, ab, beyond = float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
def holes(s):
    f = json.load(open("%s/%s.json" % (d, s)))["frames"]
    return [sum(x["holes"] for x in f[a:a + 6]) / 6 for a in range(0, 24, 6)]
m = holes(multi)
bad = 0
for k, (r, s) in enumerate(zip((3.4, 4.5, 6.2, 8.0), nearest)):
    ref = holes(s)[k]
    ok = m[k] <= rel * ref + ab and (r < 7 or m[k] <= beyond)
    print("  %s at r %.1f: holes %.3f %% (nearest circle alone, %s: %.3f %%)%s" % (multi, r, 100 * m[k], s, 100 * ref, "" if ok else "  FAIL"))
    bad += not ok
sys.exit(1 if bad else 0)
EOF
python3 "$T/check.py" "$T" c12 c1,c2,c2,c2 $HOLE_REL $HOLE_ABS $MAX_BEYOND || fail "two circles"
python3 "$T/check.py" "$T" c123 c1,c2,c3,c3 $HOLE_REL $HOLE_ABS $MAX_BEYOND || fail "three circles"
echo "circles.sh: ok"
