#!/bin/sh
# render.sh: `ldir render` end to end on a captured (and prepped) test sphere and paths/tiny.path:
# every mode to EXR and PNG, channels, --stats lines, --chunk 0/2 + 1/2 equal to the whole,
# --frames, --resume, --discard, --threads 1 vs 2, 3 and 8 in every mode, --cache-mb 1 and no huge-page heap giving the same pixels,
# --recon, --grad, --edge, --select, --dump-ldi, exit codes. Env: LDIR (optimised binary), ROOT (the tree).
set -u
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "render.sh: $*" >&2; exit 1; }
P="$ROOT/paths/tiny.path"
D="$T/ds"
"$LDIR" --quiet capture "$ROOT/scenes/test_sphere.scene" -o "$D" || fail "capture failed"
cp -r "$D" "$T/noprep"
"$LDIR" --quiet prep "$D" || fail "prep failed"

for m in adaptive sparse dense splat mesh; do
  "$LDIR" --quiet render "$D" "$P" --mode $m -o "$T/$m/f.####.exr" --stats "$T/$m.jsonl" || fail "$m exr"
  for k in 0000 0001 0002 0003; do
    [ -f "$T/$m/f.$k.exr" ] || fail "$m: missing f.$k.exr"
  done
  [ "$(ls "$T/$m" | wc -l)" -eq 4 ] || fail "$m: expected exactly 4 files"
  oiiotool --info -v "$T/$m/f.0002.exr" | grep -q "channel list: R, G, B, A, Z" || fail "$m: channels"
  oiiotool --info "$T/$m/f.0002.exr" | grep -q "64 x   48" || fail "$m: resolution"
  [ "$(wc -l < "$T/$m.jsonl")" -eq 4 ] || fail "$m: expected 4 stats lines"
  for key in '"frame":3' "\"mode\":\"$m\"" '"ms_total":' '"ms_write":' '"views":' '"samples":' \
             '"ldi_layers_max":' '"holes":' '"holes_bbox":' '"regenerated":true' '"patches":' \
             '"cache_bytes":' '"thread":0'; do
    grep -q "$key" "$T/$m.jsonl" || fail "$m: stats lack $key"
  done
  # something was drawn: coverage somewhere (A max 1) and holes elsewhere (A min 0)
  oiiotool "$T/$m/f.0001.exr" --ch A --printstats | grep -q "Stats Max: 1.0" || fail "$m: no coverage"
  oiiotool "$T/$m/f.0001.exr" --ch A --printstats | grep -q "Stats Min: 0.0" || fail "$m: no holes"

  # PNG: R G B A, sRGB-tagged, holes transparent (the sphere does not reach the corner);
  # --hole-color paints them opaque
  "$LDIR" --quiet render "$D" "$P" --mode $m -o "$T/png$m/f.##.png" || fail "$m png"
  [ -f "$T/png$m/f.03.png" ] || fail "$m: missing f.03.png"
  oiiotool --info -v "$T/png$m/f.03.png" > "$T/info.txt"
  grep -q "channel list: R, G, B, A$" "$T/info.txt" || fail "$m: png channels"
  grep -q 'oiio:ColorSpace: "sRGB"' "$T/info.txt" || fail "$m: png not tagged sRGB"
  oiiotool --info --dumpdata "$T/png$m/f.03.png" | grep -q "Pixel (0, 0): 0 0 0 0" ||
    fail "$m: png hole not transparent"
  "$LDIR" --quiet render "$D" "$P" --mode $m -o "$T/hc$m/f.##.png" --hole-color=1,0,1 || fail "$m --hole-color"
  oiiotool --info --dumpdata "$T/hc$m/f.03.png" | grep -q "Pixel (0, 0): 255 0 255 255" ||
    fail "$m: png hole colour"

  # chunks 0/2 and 1/2 together equal the whole, pixel for pixel
  "$LDIR" --quiet render "$D" "$P" --mode $m -o "$T/c$m/f.####.exr" --chunk 1/2 || fail "$m chunk 1/2"
  [ -f "$T/c$m/f.0000.exr" ] && fail "$m: chunk 1/2 wrote frame 0"
  "$LDIR" --quiet render "$D" "$P" --mode $m -o "$T/c$m/f.####.exr" --chunk 0/2 || fail "$m chunk 0/2"
  for k in 0000 0001 0002 0003; do
    idiff -q -fail 0 "$T/$m/f.$k.exr" "$T/c$m/f.$k.exr" >/dev/null || fail "$m: chunk frame $k differs"
  done
done

# adaptive is the default mode and uses patches
grep -q '"mode":"adaptive"' "$T/adaptive.jsonl" || fail "adaptive stats"
grep -q '"patches":0,' "$T/adaptive.jsonl" && fail "adaptive: a frame without patches"

# --frames: only 2..3 (the default mode: adaptive)
"$LDIR" --quiet render "$D" "$P" -o "$T/fr/f.####.exr" --frames 2-3 || fail "--frames"
[ "$(ls "$T/fr" | wc -l)" -eq 2 ] && [ -f "$T/fr/f.0002.exr" ] && [ -f "$T/fr/f.0003.exr" ] ||
  fail "--frames 2-3 wrote the wrong files"
idiff -q -fail 0 "$T/adaptive/f.0003.exr" "$T/fr/f.0003.exr" >/dev/null || fail "--frames pixels differ"
# dense mode from frame 1: its second LDI has more source images than its first (the map grows)
"$LDIR" --quiet render "$D" "$P" --mode dense -o "$T/frd/f.####.exr" --frames 1-2 || fail "dense --frames 1-2"
for k in 0001 0002; do
  idiff -q -fail 0 "$T/dense/f.$k.exr" "$T/frd/f.$k.exr" >/dev/null || fail "dense --frames 1-2: frame $k differs"
done

# --threads 2 and a 1 MiB cache: the same pixels as one thread with the default cache
for m in adaptive sparse; do
  "$LDIR" --quiet render "$D" "$P" --mode $m -o "$T/th$m/f.####.exr" --threads 2 --stats "$T/th$m.jsonl" ||
    fail "$m --threads 2"
  grep -q '"thread":1' "$T/th$m.jsonl" || fail "$m: no frame on thread 1"
  [ "$(wc -l < "$T/th$m.jsonl")" -eq 4 ] || fail "$m --threads: expected 4 stats lines"
  "$LDIR" --quiet render "$D" "$P" --mode $m -o "$T/cm$m/f.####.exr" --cache-mb 1 || fail "$m --cache-mb 1"
  for k in 0000 0001 0002 0003; do
    idiff -q -fail 0 "$T/$m/f.$k.exr" "$T/th$m/f.$k.exr" >/dev/null || fail "$m: --threads 2 frame $k differs"
    idiff -q -fail 0 "$T/$m/f.$k.exr" "$T/cm$m/f.$k.exr" >/dev/null || fail "$m: --cache-mb 1 frame $k differs"
  done
done
# every --threads value gives the same frames (render/run.h): dense and splat on 2, sparse on 3
# (more threads than a chunk's frames: one a frame) and 8 (clamped to the 4 frames); mesh renders
# on one thread whatever --threads says, and says so
for mt in dense:2 splat:2 sparse:3 sparse:8 mesh:2; do
  m=${mt%:*}; n=${mt#*:}
  "$LDIR" render "$D" "$P" --mode $m -o "$T/t$n$m/f.####.exr" --threads $n --stats "$T/t$n$m.jsonl" \
    > /dev/null 2> "$T/t$n$m.err" || fail "$m --threads $n"
  for k in 0000 0001 0002 0003; do
    idiff -q -fail 0 "$T/$m/f.$k.exr" "$T/t$n$m/f.$k.exr" >/dev/null || fail "$m: --threads $n frame $k differs"
  done
  [ "$(grep -o '"thread":[0-9]*' "$T/t$n$m.jsonl" | sort -u | wc -l)" -eq "$([ $m = mesh ] && echo 1 || echo $((n < 4 ? n : 4)))" ] ||
    fail "$m --threads $n: frames on $(grep -o '"thread":[0-9]*' "$T/t$n$m.jsonl" | sort -u | tr '\n' ' ')"
done
grep -q 'mesh renders on one thread' "$T/t2mesh.err" || fail "mesh --threads 2: no warning"
# the heap on huge pages (core/hugeheap.h): said in the verbose log, and the same pixels without it
"$LDIR" --verbose render "$D" "$P" --mode sparse --discard > /dev/null 2> "$T/hh.log" || fail "--verbose render"
if grep -qE '\[(always|madvise)\]' /sys/kernel/mm/transparent_hugepage/enabled 2>/dev/null; then
  grep -qE '^heap: [1-9][0-9]* MiB advised for transparent huge pages' "$T/hh.log" || fail "no huge-page heap: $(grep heap "$T/hh.log")"
else
  grep -q '^heap: no huge pages' "$T/hh.log" || fail "huge pages claimed without THP"
fi
LDIR_HUGEHEAP=0 "$LDIR" --verbose render "$D" "$P" --mode sparse --discard > /dev/null 2> "$T/hh0.log" || fail "LDIR_HUGEHEAP=0 render"
grep -q '^heap: no huge pages (LDIR_HUGEHEAP=0)' "$T/hh0.log" || fail "LDIR_HUGEHEAP=0 not honoured"
for m in adaptive sparse; do
  LDIR_HUGEHEAP=0 "$LDIR" --quiet render "$D" "$P" --mode $m -o "$T/hh$m/f.####.exr" || fail "$m LDIR_HUGEHEAP=0"
  for k in 0000 0001 0002 0003; do
    idiff -q -fail 0 "$T/$m/f.$k.exr" "$T/hh$m/f.$k.exr" >/dev/null || fail "$m: frame $k differs without huge pages"
  done
done
# frame order of the stats with threads
[ "$(grep -o '"frame":[0-9]*' "$T/thadaptive.jsonl" | tr -d '"frame:' | tr '\n' ' ')" = "0 1 2 3 " ] ||
  fail "--threads: stats not in frame order"

# --recon points is the point warp (differs from the default crack-free one somewhere), --select
"$LDIR" --quiet render "$D" "$P" -o "$T/rp/f.####.exr" --recon points || fail "--recon points"
"$LDIR" --quiet render "$D" "$P" --mode sparse -o "$T/rf/f.####.exr" --recon foot || fail "--recon foot"
idiff -q -fail 0 "$T/sparse/f.0001.exr" "$T/rf/f.0001.exr" >/dev/null 2>&1 && fail "sparse --recon foot equals points?"
"$LDIR" --quiet render "$D" "$P" -o "$T/sf/f.####.exr" --select frustum || fail "--select frustum"

# --grad (the blend kernel's colour step): on is the adaptive default; off differs on frames that
# reuse an LDI (a path of 1-degree steps: tiny.path's 90-degree frames each build their own)
printf 'res 64 48\nfov 30\norbit radius 3 height 0.5 from 0 step 1 frames 3\n' > "$T/near.path"
"$LDIR" --quiet render "$D" "$T/near.path" -o "$T/g1/f.####.exr" --stats "$T/g1.jsonl" || fail "near path"
grep -q '"regenerated":false' "$T/g1.jsonl" || fail "near path: no frame reuses an LDI"
"$LDIR" --quiet render "$D" "$T/near.path" -o "$T/gon/f.####.exr" --grad on || fail "--grad on"
"$LDIR" --quiet render "$D" "$T/near.path" -o "$T/goff/f.####.exr" --grad off || fail "--grad off"
gdiff=0
for k in 0000 0001 0002; do
  idiff -q -fail 0 "$T/g1/f.$k.exr" "$T/gon/f.$k.exr" >/dev/null || fail "--grad on differs from the default"
  idiff -q -fail 0 "$T/g1/f.$k.exr" "$T/goff/f.$k.exr" >/dev/null 2>&1 || gdiff=1
done
[ $gdiff -eq 1 ] || fail "--grad off changes no pixel"
# --edge (occlusion edges at LDI build): on is the adaptive default; off and on for a baseline run
"$LDIR" --quiet render "$D" "$T/near.path" -o "$T/eon/f.####.exr" --edge on || fail "--edge on"
"$LDIR" --quiet render "$D" "$T/near.path" -o "$T/eoff/f.####.exr" --edge off || fail "--edge off"
"$LDIR" --quiet render "$D" "$T/near.path" --mode dense --discard --edge on || fail "dense --edge on"
for k in 0000 0001 0002; do
  idiff -q -fail 0 "$T/g1/f.$k.exr" "$T/eon/f.$k.exr" >/dev/null || fail "--edge on differs from the default"
done

# --dump-ldi: one deep EXR per LDI built (a placeholder), named by the frame that built it, or
# just the first frame's
"$LDIR" --quiet render "$D" "$P" --discard --dump-ldi "$T/ldi/l.####.exr" --stats "$T/dump.jsonl" || fail "--dump-ldi"
built=$(grep '"regenerated":true' "$T/dump.jsonl" | grep -o '"frame":[0-9]*' | tr -d '"frame:')
[ -n "$built" ] || fail "--dump-ldi: no frame built an LDI"
for k in $built; do
  f=$(printf '%s/ldi/l.%04d.exr' "$T" "$k")
  oiiotool --info "$f" | grep -q "deep float openexr" || fail "--dump-ldi: $f is not a deep EXR"
done
[ "$(ls "$T/ldi" | wc -l)" -eq "$(echo "$built" | wc -w)" ] || fail "--dump-ldi: not one file per LDI built"
"$LDIR" --quiet render "$D" "$P" --discard --dump-ldi "$T/ldi2/l.####.exr" --frames 1-2 || fail "--dump-ldi 1-2"
for f in "$T"/ldi2/*; do
  case "$f" in */l.0001.exr|*/l.0002.exr) ;; *) fail "--dump-ldi --frames 1-2 wrote $f" ;; esac
done
"$LDIR" --quiet render "$D" "$P" --discard --dump-ldi "$T/one.exr" --frames 1-2 || fail "--dump-ldi one file"
[ -f "$T/one.exr" ] || fail "--dump-ldi without #: no file"

# --resume: only the missing frame is rendered, and it is the same
rm "$T/sparse/f.0001.exr"
"$LDIR" --quiet render "$D" "$P" --mode sparse -o "$T/sparse/f.####.exr" --resume --stats "$T/res.jsonl" || fail "resume"
[ "$(wc -l < "$T/res.jsonl")" -eq 1 ] && grep -q '"frame":1' "$T/res.jsonl" || fail "resume rendered other frames"
idiff -q -fail 0 "$T/dense/f.0001.exr" "$T/sparse/f.0001.exr" >/dev/null 2>&1 && fail "resume: sparse equals dense?"
idiff -q -fail 0 "$T/csparse/f.0001.exr" "$T/sparse/f.0001.exr" >/dev/null || fail "resume: frame differs"

# --discard writes nothing
mkdir "$T/empty"
(cd "$T/empty" && "$LDIR" --quiet render "$D" "$P" --discard --mode dense --res 32x24) || fail "discard"
[ -z "$(ls "$T/empty")" ] || fail "discard wrote files"

# exit codes: usage 2, bad input 1
code() { "$LDIR" --quiet render "$@" >/dev/null 2>"$T/err"; echo $?; }
[ "$(code)" -eq 2 ] || fail "no args: want 2"
[ "$(code "$D" "$P")" -eq 2 ] || fail "no -o: want 2"
[ "$(code "$D" "$P" -o "$T/x.tif")" -eq 2 ] || fail "bad extension: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --mode nope)" -eq 2 ] || fail "bad mode: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --chunk 2/2)" -eq 2 ] || fail "bad chunk: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --frames 3-1)" -eq 2 ] || fail "bad frames: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --frames 2-9)" -eq 2 ] || fail "frames past the path: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --res 0x3)" -eq 2 ] || fail "bad res: want 2"
[ "$(code "$T/nope" "$P" -o "$T/x.exr")" -eq 1 ] || fail "missing dataset: want 1"
grep -q "nope" "$T/err" || fail "missing dataset: message does not name it"
[ "$(code "$D" "$T/nope.path" -o "$T/x.exr")" -eq 1 ] || fail "missing path: want 1"
[ "$(code "$T/noprep" "$P" -o "$T/x.exr")" -eq 1 ] || fail "adaptive without prep: want 1"
grep -q "no adaptive data: run ldir prep" "$T/err" || fail "adaptive: message"
[ "$(code "$T/noprep" "$P" -o "$T/x.exr" --mode sparse)" -eq 0 ] || fail "sparse without prep: want 0"
[ "$(code "$D" "$P" -o "$T/x.exr" --threads 0)" -eq 2 ] || fail "--threads 0: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --threads x)" -eq 2 ] || fail "--threads x: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --grad maybe)" -eq 2 ] || fail "--grad maybe: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --edge 1)" -eq 2 ] || fail "--edge 1: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --cache-mb 0)" -eq 2 ] || fail "--cache-mb 0: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --recon nope)" -eq 2 ] || fail "--recon nope: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --select nope)" -eq 2 ] || fail "--select nope: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --dump-ldi "$T/l.png")" -eq 2 ] || fail "--dump-ldi .png: want 2"
[ "$(code "$D" "$P" -o "$T/x.exr" --mode mesh --dump-ldi "$T/l.exr")" -eq 2 ] || fail "mesh --dump-ldi: want 2"

# the image library is a plugin loaded on first use (src/image/img_load.c), and EXR goes through
# OpenEXRCore without it (src/image/img_io.c): without the plugin a command that needs no image
# still runs, an EXR render in every mode (views read, frames written) gives the same pixels as
# with it, and a PNG render fails with exit 1, naming the plugin, and writes no frame. The GL code
# is a plugin too (src/capture/gl_load.c): $T/glonly holds it alone, for mesh mode.
LDIR_LIBDIR="$T/nolib" "$LDIR" --help > /dev/null || fail "--help needs the image plugin"
mkdir -p "$T/glonly" && ln -s "$(cd "$(dirname "$LDIR")" && pwd)/ldir-gl.so" "$T/glonly/ldir-gl.so"
for m in adaptive dense mesh; do
  LDIR_LIBDIR="$T/glonly" "$LDIR" --quiet render "$D" "$P" --mode $m -o "$T/nolib$m/f.####.exr" 2> "$T/nolib.err" ||
    fail "$m: an EXR render needs the image plugin: $(cat "$T/nolib.err")"
  for k in 0000 0003; do
    oiiotool "$T/nolib$m/f.$k.exr" --diff "$T/$m/f.$k.exr" > "$T/diff.txt" 2>&1 ||
      fail "$m: frame $k without the plugin differs: $(cat "$T/diff.txt")"
  done
done
rc=0
LDIR_LIBDIR="$T/nolib" "$LDIR" --quiet render "$D" "$P" --mode sparse -o "$T/nolib/f.####.png" 2> "$T/nolib.err" || rc=$?
[ "$rc" -eq 1 ] || fail "png render without the image plugin: exit $rc, want 1"
grep -q "cannot load the image library: .*nolib/ldir-oiio.so" "$T/nolib.err" || fail "no plugin: message: $(cat "$T/nolib.err")"
[ -z "$(ls "$T/nolib" 2>/dev/null)" ] || fail "no plugin: a frame was written"
# and a render of EXR frames does not even map it (the loader's own record of what it opened)
LD_DEBUG=files LD_DEBUG_OUTPUT="$T/ld" "$LDIR" --quiet render "$D" "$P" --mode dense --frames 1 -o "$T/ldout/f.####.exr" ||
  fail "render under LD_DEBUG failed"
cat "$T"/ld.* | grep -q "file=.*libOpenEXRCore" || fail "LD_DEBUG=files records nothing (the check below would be void)"
! cat "$T"/ld.* | grep -q "ldir-oiio.so" || fail "an EXR render loaded the image plugin"
! cat "$T"/ld.* | grep -q "ldir-gl.so\|libOSMesa" || fail "a dense render loaded the GL plugin"
# without the GL plugin, mesh mode fails with exit 1 naming it and writes no frame
rc=0
LDIR_LIBDIR="$T/nolib" "$LDIR" --quiet render "$D" "$P" --mode mesh -o "$T/nogl/f.####.exr" 2> "$T/nogl.err" || rc=$?
[ "$rc" -eq 1 ] || fail "mesh render without the GL plugin: exit $rc, want 1"
grep -q "cannot load the GL scanner: .*nolib/ldir-gl.so" "$T/nogl.err" || fail "no GL plugin: message: $(cat "$T/nogl.err")"
[ -z "$(ls "$T/nogl" 2>/dev/null)" ] || fail "no GL plugin: a frame was written"
exit 0
