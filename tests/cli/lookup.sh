#!/bin/sh
# lookup.sh: the patch lookup table selects (thesis 3.3.5, 3.4.1; docs/prep-graph.md, stage 9).
# A box beside a rod, captured on 32 views at 64x48, walk heights 0.1-0.5 m (below the box's top),
# rendered in adaptive mode along an orbit with --stats. Asserts:
#  - the lookup lists at most MAX_SHARE of the store's patches per LDI, on the mean over the LDI
#    builds (`listed` / `store_patches` of --stats): a camera sees the front of the box and the
#    rod, the table leaves the back out;
#  - what it leaves out is nothing the renderer would draw: the frames equal, pixel for pixel,
#    those of `--select frustum` (every patch handed to the frustum and back-face culls), so
#    holes are the same too.
# Env: LDIR (optimised binary), ROOT (the tree).
set -u
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "lookup.sh: $*" >&2; exit 1; }
MAX_SHARE=0.60

cat > "$T/s.scene" <<'EOF'
name lookup_box
light 0.3 0.8 0.5
ambient 0.25
material check color 0.9 0.9 0.9 texture checker 0.1 0.1 0.1 0.1
material rod color 0.8 0.1 0.1 texture stripes 0.04 0.9 0.9 0.9
box min -0.3 0 -0.3 max 0.3 0.6 0.3 material check
cylinder from 0.45 0 0.45 to 0.45 0.8 0.45 radius 0.03 material rod
rig circle radius 3 height 0.3 fov 30 res 64 48 dense 32 sparse_every 4
walk inner 3 outer 4 ymin 0.1 ymax 0.5
EOF
cat > "$T/o.path" <<'EOF'
res 64 48
fov 30
orbit radius 3.3 height 0.3 from 0 step 12 frames 30
EOF
"$LDIR" --quiet capture "$T/s.scene" -o "$T/ds" || fail "capture"
"$LDIR" --quiet prep "$T/ds" || fail "prep"
"$LDIR" --quiet render "$T/ds" "$T/o.path" -o "$T/l/f.####.exr" --stats "$T/l.jsonl" || fail "render"
"$LDIR" --quiet render "$T/ds" "$T/o.path" -o "$T/f/f.####.exr" --select frustum --stats "$T/f.jsonl" ||
  fail "render --select frustum"

# the mean share over the LDI builds; every adaptive frame names the store's patch count
share=$(awk '{
    if (!match($0, /"store_patches":[0-9]+/)) { bad = 1; exit }
    s = substr($0, RSTART + 16, RLENGTH - 16) + 0
    if (s <= 0) { bad = 1; exit }
    if ($0 !~ /"regenerated":true/) next
    match($0, /"listed":[0-9]+/); l = substr($0, RSTART + 9, RLENGTH - 9) + 0
    sum += l / s; n++
  } END { if (bad) print "nostore"; else if (n) printf "%.4f %d\n", sum / n, n; else print "none" }' "$T/l.jsonl")
case "$share" in nostore*|none) fail "--stats: no store_patches or no LDI build ($share)";; esac
set -- $share
echo "lookup.sh: mean listed share $1 over $2 LDI builds"
awk -v s="$1" -v m="$MAX_SHARE" 'BEGIN { exit !(s > 0 && s <= m) }' ||
  fail "the lookup lists $1 of the store per LDI, more than $MAX_SHARE"

# completeness: the same pixels as with every patch
for f in "$T"/f/f.*.exr; do
  idiff -q -fail 0 -warn 0 "$f" "$T/l/$(basename "$f")" >/dev/null 2>&1 ||
    fail "$(basename "$f"): the lookup's frame differs from --select frustum's"
done
[ "$(ls "$T"/l/f.*.exr | wc -l)" -eq 30 ] || fail "expected 30 frames"
hl=$(awk '{ match($0, /"holes":[0-9]+/); h += substr($0, RSTART + 8, RLENGTH - 8) } END { print h }' "$T/l.jsonl")
hf=$(awk '{ match($0, /"holes":[0-9]+/); h += substr($0, RSTART + 8, RLENGTH - 8) } END { print h }' "$T/f.jsonl")
[ "$hl" -le "$hf" ] || fail "holes: lookup $hl, every patch $hf"
exit 0
