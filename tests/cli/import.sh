#!/bin/sh
# import.sh: `ldir import` of a transforms.json and of a COLMAP text model made from an `ldir
# capture` of the test sphere seen in a Blender-like world (Z up, shifted across the axis): the
# imported cameras equal the capture's, its source transform is the one applied, and renders of
# a path from both datasets agree; then the refusals (exit 1, the file and field named, no
# dataset or temporary folder left) and the usage errors (exit 2).
set -u
: "${LDIR:?set LDIR to the ldir binary}" "${ROOT:?set ROOT to the repository}"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT INT TERM
fail() { echo "import.sh: $*" >&2; exit 1; }
SCENE="$ROOT/scenes/test_sphere.scene"

"$LDIR" --quiet capture "$SCENE" -o "$T/ds" || fail "capture failed"
# same A B: frames B.#.exr show what A.#.exr show (PSNR >= 50 dB over the covered pixels, holes
# at most 0.1 % of the frame)
same() {
  "$LDIR" --quiet eval "$T/r/$2.#.exr" "$T/r/$1.#.exr" --json "$T/r/$2.json" > /dev/null || fail "eval $2"
  awk -F, -v m="$2" '/^\{"frame":/ { n++; p = ""; id = ""; h = ""
      for (i = 1; i <= NF; i++) { split($i, kv, ":"); k = kv[1]; v = kv[2]
        if (k == "\"psnr_covered\"") p = v; if (k == "\"identical_covered\"") id = v; if (k == "\"holes\"") h = v }
      if (id != "true" && (p == "null" || p + 0 < 50)) bad = bad " frame " n - 1 ": psnr " p
      if (h == "" || h + 0 > 0.001) bad = bad " frame " n - 1 ": holes " h }
    END { if (n != 4) bad = bad " " n " frames"; if (bad != "") { print m ":" bad; exit 1 } }' "$T/r/$2.json" \
    || fail "$2 differs from $1"
}

# --- the capture as a transforms.json ---------------------------------------------------------
# p_src = S p_ldir, S = translate(0.4, 0.1, 0) * rotate_x(90 degrees): (x, y, z) -> (x + 0.4, 0.1 - z, y)
mkdir -p "$T/tf/rgb" "$T/tf/depth"
oiiotool --frames 0-15 "$T/ds/dense/#.exr" --ch R,G,B,A -o "$T/tf/rgb/#.exr" \
  && oiiotool --frames 0-15 "$T/ds/dense/#.exr" --ch Z -o "$T/tf/depth/#.exr" || fail "oiiotool failed"
awk 'function row(a, b, c, d) { return sprintf("[%.17g, %.17g, %.17g, %.17g]", a, b, c, d) }
  /^view / {
    # w2c rows r0 r1 r2 at fields 12..23: c2w rotation = transpose, centre = -R^T t
    for (i = 0; i < 3; i++) { for (j = 0; j < 3; j++) R[i, j] = $(12 + 4 * i + j); t[i] = $(15 + 4 * i) }
    for (i = 0; i < 3; i++) { C[i] = 0; for (j = 0; j < 3; j++) { Q[i, j] = R[j, i]; C[i] -= R[j, i] * t[j] } }
    # S: rows (1 0 0), (0 0 -1), (0 1 0); OpenGL axes: columns 1 and 2 negated
    for (j = 0; j < 3; j++) { G[0, j] = Q[0, j]; G[1, j] = -Q[2, j]; G[2, j] = Q[1, j] }
    for (i = 0; i < 3; i++) { G[i, 1] = -G[i, 1]; G[i, 2] = -G[i, 2] }
    c0 = C[0] + 0.4; c1 = 0.1 - C[2]; c2 = C[1]
    n = sprintf("%04d", $2)
    if (nf++) printf(",\n")
    printf("  {\"file_path\": \"rgb/%s.exr\", \"depth_file_path\": \"depth/%s.exr\",\n", n, n)
    printf("   \"transform_matrix\": [%s, %s, %s, [0, 0, 0, 1]]}", row(G[0,0], G[0,1], G[0,2], c0),
           row(G[1,0], G[1,1], G[1,2], c1), row(G[2,0], G[2,1], G[2,2], c2))
    w = $6; fx = $8
  }
  END { printf("\n ],\n \"fl_x\": %.17g, \"w\": %d, \"h\": 48\n}\n", fx, w) }' "$T/ds/views.txt" \
  > "$T/frames.part" || fail "awk failed"
{ printf '{\n "frames": [\n'; cat "$T/frames.part"; } > "$T/tf/transforms.json"

"$LDIR" import "$T/tf" -o "$T/imp" --sparse-every 4 > "$T/out" || fail "import of transforms.json failed"
grep -q "imported 16 views on 1 circle" "$T/out" || fail "import report: $(cat "$T/out")"
grep -q "radius 3, height 0.5, 16 views, sparse every 4" "$T/out" || fail "circle: $(cat "$T/out")"
# the source line is S^-1: (x, y, z) -> (x - 0.4, z, 0.1 - y)
awk '/^source / { split("1 0 0 -0.4 0 0 1 0 0 -1 0 0.1 0 0 0 1", w, " ")
  for (k = 1; k <= 16; k++) { d = $(k + 1) - w[k]; if (d > 1e-9 || d < -1e-9) exit 1 }; ok = 1 }
  END { exit !ok }' "$T/imp/views.txt" || fail "source transform: $(grep '^source' "$T/imp/views.txt")"
# the same cameras, azimuths and sets as the capture
awk 'NR == FNR { if ($1 == "view") { for (k = 2; k <= 27; k++) a[$2, k] = $k }; next }
  $1 == "view" { n++; for (k = 2; k <= 27; k++) { if (k == 3) { if ($k != a[$2, k]) exit 1; continue }
    d = $k - a[$2, k]; if (d > 1e-9 || d < -1e-9) { print "view " $2 " field " k ": " $k " vs " a[$2, k]; exit 1 } } }
  END { exit n != 16 }' "$T/ds/views.txt" "$T/imp/views.txt" || fail "imported cameras differ"

# renders of the path from both datasets: the same pictures
"$LDIR" --quiet render "$T/ds" "$ROOT/paths/tiny.path" --mode dense -o "$T/r/dense.a.#.exr" || fail "render (capture)"
"$LDIR" --quiet render "$T/imp" "$ROOT/paths/tiny.path" --mode dense -o "$T/r/dense.b.#.exr" || fail "render (import)"

same dense.a dense.b

# --- camera paths in the same formats: the same frames as the .path itself ------------------
"$LDIR" --quiet path "$ROOT/paths/tiny.path" --to transforms -o "$T/pt" || fail "path --to transforms"
"$LDIR" --quiet render "$T/ds" "$T/pt/transforms.json" --mode dense -o "$T/r/tfpath.#.exr" || fail "render transforms.json"
same dense.a tfpath
# in the imported source's world (--dataset), as COLMAP reads and writes it
"$LDIR" --quiet path "$ROOT/paths/tiny.path" --to colmap --dataset "$T/imp" -o "$T/pc" || fail "path --to colmap"
mkdir -p "$T/pcb" "$T/pct"
colmap model_converter --input_path "$T/pc" --output_path "$T/pcb" --output_type BIN > "$T/colmap.log" 2>&1 \
  && colmap model_converter --input_path "$T/pcb" --output_path "$T/pct" --output_type TXT >> "$T/colmap.log" 2>&1 \
  || fail "colmap model_converter: $(cat "$T/colmap.log")"
for f in cameras.txt images.txt; do
  awk 'NR == FNR { if ($0 !~ /^#/ && NF) a[++n] = $0; next }
    $0 !~ /^#/ && NF { m++; split(a[m], x, " "); if (NF != split(a[m], x, " ")) exit 1
      for (k = 1; k <= NF; k++) { if ($k == x[k]) continue; d = $k - x[k]; if (d > 1e-12 || d < -1e-12) exit 1 } }
    END { exit m != n || n == 0 }' "$T/pc/$f" "$T/pct/$f" || fail "COLMAP's $f differs from ldir's"
done
# COLMAP's own reading of the poses: the camera centres it computes (NVM export) are the path's
# eyes in the source's world, S(3 sin a, 0.5, 3 cos a) = (3 sin a + 0.4, 0.1 - 3 cos a, 0.5)
colmap model_converter --input_path "$T/pc" --output_path "$T/pc.nvm" --output_type NVM >> "$T/colmap.log" 2>&1 \
  || fail "colmap model_converter NVM: $(cat "$T/colmap.log")"
awk '/^frame_/ { k = substr($1, 7, 4) + 0; a = k * atan2(1, 0)
    d = ($7 - 3 * sin(a) - 0.4) ^ 2 + ($8 - 0.1 + 3 * cos(a)) ^ 2 + ($9 - 0.5) ^ 2
    if (d > 1e-18) { print "frame " k ": COLMAP puts the camera at " $7 " " $8 " " $9; exit 1 }; n++ }
  END { exit n != 4 }' "$T/pc.nvm" || fail "COLMAP reads other camera centres"
"$LDIR" --quiet render "$T/imp" "$T/pct/images.txt" --mode dense -o "$T/r/cmpath.#.exr" || fail "render images.txt"
same dense.b cmpath
# an MPEG pose trace in the source's world (Z up): camera k at azimuth 90k looks along yaw 90 + 90k
awk 'BEGIN { print "X,Y,Z,Yaw,Pitch,Roll"; for (k = 0; k < 4; k++) { a = k * atan2(1, 0)
  printf("%.17g,%.17g,0.5,%d,0,0\n", 3 * sin(a) + 0.4, 0.1 - 3 * cos(a), 90 + 90 * k) } }' > "$T/poses.csv"
"$LDIR" --quiet render "$T/imp" "$T/poses.csv" --mode dense -o "$T/r/csvpath.#.exr" || fail "render poses.csv"
same dense.b csvpath

# --- the same capture as a COLMAP model with depth EXRs ---------------------------------------
mkdir -p "$T/cm/sparse" "$T/cm/images" "$T/cm/depth"
awk '/^view / { if (!done++) printf("1 PINHOLE %d %d %.17g %.17g %.17g %.17g\n", $6, $7, $8, $9, $10, $11) }' \
  "$T/ds/views.txt" > "$T/cm/sparse/cameras.txt"
# w2c (OpenCV axes = ldir's) as a quaternion; ldir's world is COLMAP's here
awk '/^view / { for (i = 0; i < 3; i++) for (j = 0; j < 3; j++) R[i, j] = $(12 + 4 * i + j)
    tr = R[0,0] + R[1,1] + R[2,2]
    if (tr > 0) { s = 2 * sqrt(tr + 1); w = s / 4; x = (R[2,1] - R[1,2]) / s; y = (R[0,2] - R[2,0]) / s; z = (R[1,0] - R[0,1]) / s }
    else if (R[0,0] > R[1,1] && R[0,0] > R[2,2]) { s = 2 * sqrt(1 + R[0,0] - R[1,1] - R[2,2]); w = (R[2,1] - R[1,2]) / s; x = s / 4; y = (R[0,1] + R[1,0]) / s; z = (R[0,2] + R[2,0]) / s }
    else if (R[1,1] > R[2,2]) { s = 2 * sqrt(1 + R[1,1] - R[0,0] - R[2,2]); w = (R[0,2] - R[2,0]) / s; x = (R[0,1] + R[1,0]) / s; y = s / 4; z = (R[1,2] + R[2,1]) / s }
    else { s = 2 * sqrt(1 + R[2,2] - R[0,0] - R[1,1]); w = (R[1,0] - R[0,1]) / s; x = (R[0,2] + R[2,0]) / s; y = (R[1,2] + R[2,1]) / s; z = s / 4 }
    printf("%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g 1 v%02d.exr\n\n", $2 + 1, w, x, y, z, $15, $19, $23, $2) }' \
  "$T/ds/views.txt" > "$T/cm/sparse/images.txt"
for k in $(seq 0 15); do
  n=$(printf '%04d' "$k"); v=$(printf 'v%02d' "$k")
  cp "$T/tf/rgb/$n.exr" "$T/cm/images/$v.exr" && cp "$T/tf/depth/$n.exr" "$T/cm/depth/$v.exr" || fail "copy"
done
"$LDIR" --quiet import "$T/cm" -o "$T/cimp" || fail "import of the COLMAP model failed"
awk 'NR == FNR { if ($1 == "view") { for (k = 4; k <= 27; k++) a[$2, k] = $k }; next }
  $1 == "view" { n++; for (k = 4; k <= 27; k++) { d = $k - a[$2, k]; if (d > 1e-9 || d < -1e-9) exit 1 } }
  END { exit n != 16 }' "$T/ds/views.txt" "$T/cimp/views.txt" || fail "COLMAP cameras differ"

# --- refusals: exit 1, named, nothing left ----------------------------------------------------
# bad NAME SED: a copy of tf/ with transforms.json edited by SED must be refused naming NAME
bad() {
  rm -rf "$T/b" "$T/bout"; cp -r "$T/tf" "$T/b"
  sed "$2" "$T/tf/transforms.json" > "$T/b/transforms.json"
  "$LDIR" --quiet import "$T/b" -o "$T/bout" 2> "$T/err"; rc=$?
  [ "$rc" -eq 1 ] || fail "$1: exit $rc, want 1"
  grep -q -- "$1" "$T/err" || fail "$1 not in: $(cat "$T/err")"
  [ ! -e "$T/bout" ] || fail "$1: dataset left behind"
  [ -z "$(ls -A "$T" | grep '^\.bout')" ] || fail "$1: temporary folder left behind"
}
bad 'transforms.json:3:3: JSON does not parse' '3s/^  {/  x{/'
bad 'frames\[0\].transform_matrix: entry 3 is not a finite number' '4s/\[\([^,]*\), \([^,]*\), \([^,]*\), [^]]*\]/[\1, \2, \3, 1e999]/'
bad 'frames\[1\].transform_matrix is not rigid' '6s/\[\([-0-9.e]*\),/[2,/'
bad 'unknown camera_model .FISHEYE' 's/"fl_x"/"camera_model": "FISHEYE", "fl_x"/'
bad 'frames\[2\].depth_file_path: no such file' 's|depth/0002.exr|depth/none.exr|'
bad 'image is 64x48, .* says 32x48 (frames\[0\])' 's/"w": 64/"w": 32/'
bad 'frames\[5\] is off its circle by' '14s/\(\[\[[^]]*, \)[-0-9.e]*\]/\10.2]/'
# the same off-circle view ($T/b still holds the last bad case) with --views-only: imported,
# said so, rendered by a view-based mode, refused by prep
"$LDIR" --quiet import "$T/b" -o "$T/vo" --views-only 2> "$T/err" || fail "--views-only: $(cat "$T/err")"
grep -q "is for the view-based modes only .*frames\[5\] is off its circle" "$T/err" \
  || fail "--views-only not said: $(cat "$T/err")"
grep -q "^views-only$" "$T/vo/views.txt" || fail "views.txt has no views-only line"
"$LDIR" --quiet render "$T/vo" "$ROOT/paths/tiny.path" --mode sparse -o "$T/r/vo.#.exr" || fail "render views-only"
"$LDIR" --quiet prep "$T/vo" 2> "$T/err"; rc=$?
[ "$rc" -eq 1 ] && grep -q "for the view-based modes only" "$T/err" || fail "prep of views-only: exit $rc, $(cat "$T/err")"
sed -i 's/PINHOLE/OPENCV_FISHEYE/' "$T/cm/sparse/cameras.txt"
"$LDIR" --quiet import "$T/cm" -o "$T/bout" 2> "$T/err"; rc=$?
[ "$rc" -eq 1 ] && grep -q "cameras.txt:1: camera 1: unknown camera model 'OPENCV_FISHEYE'" "$T/err" \
  || fail "COLMAP model: exit $rc, $(cat "$T/err")"

mkdir -p "$T/empty"
"$LDIR" --quiet import "$T/empty" -o "$T/bout" 2> "$T/err"; rc=$?
[ "$rc" -eq 1 ] && grep -q "empty: not an import source" "$T/err" || fail "empty folder: exit $rc, $(cat "$T/err")"

# --- usage errors: exit 2 ---------------------------------------------------------------------
"$LDIR" path "$ROOT/paths/tiny.path" -o "$T/bout" 2> /dev/null; rc=$?
[ "$rc" -eq 2 ] || fail "path without --to: exit $rc, want 2"
"$LDIR" import "$T/tf" -o "$T/bout" --format nerf 2> /dev/null; rc=$?
[ "$rc" -eq 2 ] || fail "--format nerf: exit $rc, want 2"
"$LDIR" import "$T/tf" -o "$T/bout" --sparse-every 0 2> /dev/null; rc=$?
[ "$rc" -eq 2 ] || fail "--sparse-every 0: exit $rc, want 2"
"$LDIR" import "$T/tf" -o "$T/bout" --tolerance 5 2> /dev/null; rc=$?
[ "$rc" -eq 2 ] || fail "--tolerance 5: exit $rc, want 2"
exit 0
