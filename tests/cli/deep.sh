#!/bin/sh
# deep.sh: `ldir render --dump-ldi` deep EXRs end to end on the captured test sphere: ZIPS in the
# header, tidy samples (Z strictly increasing in every pixel), no samples where nothing lands;
# `--dump-at frame` at the frame's size, whose `oiiotool --flatten` equals the frame of
# `--recon points --fill off` (sparse and adaptive); the LDI file's worldToCamera/worldToNDC
# carrying its samples onto the frame file's pixels and depths; usage errors.
# Env: LDIR (optimised binary), ROOT (the tree).
set -u
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "deep.sh: $*" >&2; exit 1; }
code() { "$@" >/dev/null 2>"$T/err.txt"; echo $?; }
P="$ROOT/paths/tiny.path"
D="$T/ds"
"$LDIR" --quiet capture "$ROOT/scenes/test_sphere.scene" -o "$D" || fail "capture failed"
"$LDIR" --quiet prep "$D" || fail "prep failed"

# Per pixel: samples sorted by Z, strictly (tidy point samples); none where the frame has A = 0,
# some where it has A = 1. Arguments: the deep file's and the frame's `oiiotool --dumpdata`.
tidy_check() {
  python3 - "$1" "$2" <<'PY'
import re, sys
deep, frame = {}, {}
for line in open(sys.argv[1]):
    g = re.match(r"\s*Pixel \((\d+), (\d+)\): (\d+) samples(.*)", line)
    if not g: continue
    zs = [float(z) for z in re.findall(r"Z=(\S+)", g.group(4))]
    if len(zs) != int(g.group(3)): sys.exit("pixel %s,%s: %s samples, %d Z" % (g.group(1), g.group(2), g.group(3), len(zs)))
    if any(not a < b for a, b in zip(zs, zs[1:])): sys.exit("pixel %s,%s not tidy: %s" % (g.group(1), g.group(2), zs))
    deep[(int(g.group(1)), int(g.group(2)))] = len(zs)
for line in open(sys.argv[2]):
    g = re.match(r"\s*Pixel \((\d+), (\d+)\): (.*)", line)
    if g: frame[(int(g.group(1)), int(g.group(2)))] = float(g.group(3).split()[3])  # R G B A Z
if set(deep) != set(frame): sys.exit("deep and frame pixels differ")
bad = [p for p in deep if (deep[p] > 0) != (frame[p] == 1.0)]
if bad: sys.exit("samples where the frame has a hole, or none where it has coverage: %s" % bad[:5])
if not any(deep.values()) or all(deep.values()): sys.exit("no samples, or no empty pixel")
PY
}

# The flattened deep frame equals the frame, every channel of every pixel, but Z is compared as
# Z * A: flatten gives Z = 1e30 where a pixel has no sample, the frame 0.
flat_check() {
  oiiotool "$1" --flatten --dup --ch "R=1.0,G=1.0,B=1.0,A=1.0,Z=A" --mul -o "$T/flat.exr" &&
    idiff -q -fail 0 "$T/flat.exr" "$2" >/dev/null
}

for m in sparse adaptive; do
  "$LDIR" --quiet render "$D" "$P" --mode $m --recon points --fill off -o "$T/$m/f.####.exr" \
    --dump-ldi "$T/$m/d.####.exr" --dump-at frame || fail "$m: render --dump-at frame"
  [ "$(ls "$T/$m"/d.*.exr | wc -l)" -eq 4 ] || fail "$m: not one deep file per frame"
  for k in 0000 0001 0002 0003; do
    f="$T/$m/d.$k.exr"
    oiiotool --info -v --dumpdata "$f" > "$T/info.txt" || fail "$m: $f unreadable"
    grep -q "64 x   48, 5 channel, deep float openexr" "$T/info.txt" || fail "$m: $f not a 64x48 deep EXR"
    grep -q 'compression: "zips"' "$T/info.txt" || fail "$m: $f not ZIPS"
    grep -q "channel list: R, G, B, A, Z$" "$T/info.txt" || fail "$m: $f channels"
    grep -q "worldToNDC:" "$T/info.txt" || fail "$m: $f has no worldToNDC"
    oiiotool --dumpdata "$T/$m/f.$k.exr" > "$T/fd.txt" || fail "$m: dumpdata f.$k.exr"
    msg=$(tidy_check "$T/info.txt" "$T/fd.txt") || fail "$m: frame $k: $msg"
    flat_check "$f" "$T/$m/f.$k.exr" || fail "$m: frame $k: oiiotool --flatten is not the frame"
  done
done
# the default reconstruction (blend footprints and crack fill) is not what the deep frame stands for
"$LDIR" --quiet render "$D" "$P" --frames 1 -o "$T/blend/f.####.exr" || fail "adaptive default"
idiff -q -fail 0 "$T/blend/f.0001.exr" "$T/adaptive/f.0001.exr" >/dev/null 2>&1 &&
  fail "adaptive's default frame equals its points frame: the check above would say nothing"

# The LDI dump: ZIPS, tidy, its own (larger) camera. Its worldToCamera/worldToNDC put each sample
# in the world; the frame file's put that point on a pixel of the frame file that holds a sample
# at its depth (the frame drawn from this LDI: frame 0 builds the first one).
"$LDIR" --quiet render "$D" "$P" --mode sparse --frames 0 --discard --dump-ldi "$T/l.exr" ||
  fail "--dump-ldi (ldi)"
oiiotool --info -v --dumpdata "$T/l.exr" > "$T/linfo.txt" || fail "l.exr unreadable"
grep -q 'compression: "zips"' "$T/linfo.txt" || fail "LDI dump not ZIPS"
grep -q "64 x   48," "$T/linfo.txt" && fail "LDI dump at the frame's size: no guard band?"
oiiotool --info -v --dumpdata "$T/sparse/d.0000.exr" > "$T/dinfo.txt" || fail "oiiotool on d.0000.exr"
python3 - "$T/linfo.txt" "$T/dinfo.txt" <<'PY' || fail "the attributes do not carry the LDI onto the frame"
import re, sys
def info(path):
    s = open(path).read()
    m = {k: [float(x) for x in re.search(r"^\s*" + k + r": (.*)$", s, re.M).group(1).split(",")] for k in ("worldToNDC", "worldToCamera")}
    w, h = (int(x) for x in re.search(r"(\d+) x +(\d+)", s).groups())
    return m, w, h
def samples(lines):
    for line in lines:
        g = re.match(r"\s*Pixel \((\d+), (\d+)\): (\d+) samples(.*)", line)
        if g: yield int(g.group(1)), int(g.group(2)), [float(z) for z in re.findall(r"Z=(\S+)", g.group(4))]
def col(p, M, c): return sum(p[r] * M[4 * r + c] for r in range(3)) + M[12 + c]
def det3(a): return (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                     + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))
def unproject(m, w, h, x, y, z):
    # (P M_ndc)_x = u (P M_ndc)_w, likewise v, (P M_cam)_z = Z: three linear equations in P (Cramer)
    n, c, u, v = m["worldToNDC"], m["worldToCamera"], (x + 0.5) / w, (y + 0.5) / h
    A = [[n[4 * r] - u * n[4 * r + 3] for r in range(3)], [n[4 * r + 1] - v * n[4 * r + 3] for r in range(3)], [c[4 * r + 2] for r in range(3)]]
    b = [u * n[15] - n[12], v * n[15] - n[13], z - c[14]]
    d = det3(A)
    return [det3([[b[i] if j == k else A[i][j] for j in range(3)] for i in range(3)]) / d for k in range(3)]
lm, lw, lh = info(sys.argv[1])
fm, fw, fh = info(sys.argv[2])
fz = {(x, y): zs for x, y, zs in samples(open(sys.argv[2]))}
inside = matched = ambiguous = 0
for x, y, zs in samples(open(sys.argv[1])):
    for z in zs:
        p = unproject(lm, lw, lh, x, y, z)
        qw = col(p, fm["worldToNDC"], 3)
        if qw <= 0: continue
        u, v = col(p, fm["worldToNDC"], 0) / qw * fw, col(p, fm["worldToNDC"], 1) / qw * fh
        if not (0 <= u < fw and 0 <= v < fh): continue
        if min(u % 1, 1 - u % 1, v % 1, 1 - v % 1) < 1e-3: ambiguous += 1; continue
        inside += 1
        zc = col(p, fm["worldToCamera"], 2)
        matched += any(abs(s - zc) <= 1e-4 * zc for s in fz.get((int(u), int(v)), []))
total = sum(len(zs) for zs in fz.values())
ok = inside > 100 and matched == inside and inside <= total <= inside + ambiguous
if not ok: sys.exit("inside %d matched %d ambiguous %d frame samples %d" % (inside, matched, ambiguous, total))
PY

# ---- usage ----
[ "$(code "$LDIR" render "$D" "$P" --discard --dump-at frame)" -eq 2 ] || fail "--dump-at without --dump-ldi: want 2"
grep -q "dump-ldi" "$T/err.txt" || fail "--dump-at without --dump-ldi: unclear: $(cat "$T/err.txt")"
[ "$(code "$LDIR" render "$D" "$P" --discard --dump-ldi "$T/x.exr" --dump-at=key)" -eq 2 ] || fail "--dump-at key: want 2"
grep -q "ldi or frame" "$T/err.txt" || fail "--dump-at key: unclear: $(cat "$T/err.txt")"
[ -e "$T/x.exr" ] && fail "a refused command wrote a deep file"
exit 0
