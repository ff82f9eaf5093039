#!/bin/sh
# frames.sh: frames that fit users' tools (issue 18) on the test sphere and paths/tiny.path:
# frame patterns (%04d, @@, a lone #) and frame specs (K, A-B, A-BxS, lists) in render, truth and
# eval; PNG frames sRGB with alpha evaluating like EXR; eval refusing a bad spec; --json - and
# --stats - on stdout; --opt=value; -q/-v anywhere; --version; PNG and EXR writes under a file-size
# limit (a full disk for one file) failing with exit 1 and leaving no file behind.
# Env: LDIR (optimised binary), ROOT (the tree).
set -u
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "frames.sh: $*" >&2; exit 1; }
P="$ROOT/paths/tiny.path"
S="$ROOT/scenes/test_sphere.scene"
D="$T/ds"
"$LDIR" -q capture "$S" -o "$D" || fail "capture failed"
# exactly the files $2.. exist in folder $1
only() {
  d=$1; shift
  want=$(for f in "$@"; do echo "$f"; done | LC_ALL=C sort | tr '\n' ' ')
  got=$(ls "$d" | LC_ALL=C sort | tr '\n' ' ')
  [ "$got" = "$want" ] || fail "$d holds '$got', want '$want'"
}

# ---- patterns and specs ----
"$LDIR" -q render "$D" "$P" --mode sparse --frames 0-3x2,1 -o "$T/a/f.%04d.exr" || fail "render %04d"
only "$T/a" f.0000.exr f.0001.exr f.0002.exr
"$LDIR" render "$D" "$P" --mode=sparse --frames=3 -o "$T/b/f.@@.png" -q || fail "render @@ --frames=3"
only "$T/b" f.03.png
"$LDIR" truth "$S" "$P" --frames 1-3x2 -o "$T/t/t.#.exr" -v > /dev/null 2>&1 || fail "truth #"
only "$T/t" t.0001.exr t.0003.exr
# oiiotool reads the same names
oiiotool --frames 1,3 "$T/t/t.#.exr" --printstats > /dev/null 2>&1 || fail "oiiotool cannot read t.#.exr"
"$LDIR" -q truth "$S" "$P" --frames 0-2 -o "$T/t/t.#.exr" || fail "truth 0-2"
"$LDIR" -q eval "$T/a/f.%04d.exr" "$T/t/t.@@@@.exr" --frames=0,2 --json "$T/e.json" > /dev/null ||
  fail "eval over two pattern styles"
python3 -c 'import json, sys; sys.exit([f["frame"] for f in json.load(open(sys.argv[1]))["frames"]] != [0, 2])' \
  "$T/e.json" || fail "eval --frames=0,2 compared other frames"
# the gather step of a sharded render names frames the same way
for pat in "$T/a/f.%04d.exr" "$T/t/t.#.exr" "$T/t/t.@@@@.exr" "$T/t/t.####.exr"; do
  sh "$ROOT/scripts/ldir-gather.sh" "$pat" 0-2 --quiet > /dev/null 2> "$T/g.txt" || fail "gather $pat: $(cat "$T/g.txt")"
done
sh "$ROOT/scripts/ldir-gather.sh" "$T/b/f.@@.png" 3-3 --quiet > /dev/null 2>&1 || fail "gather f.@@.png"
sh "$ROOT/scripts/ldir-gather.sh" "$T/t/t.@@.exr" 0-2 --quiet > /dev/null 2>&1 && fail "gather t.@@.exr found frames that are not there"
code() { "$@" > /dev/null 2> "$T/err.txt"; echo $?; }
[ "$(code "$LDIR" render "$D" "$P" --discard --frames 3-1)" -eq 2 ] || fail "--frames 3-1: want 2"
grep -q "frames '3-1'" "$T/err.txt" || fail "--frames 3-1: unclear: $(cat "$T/err.txt")"
[ "$(code "$LDIR" render "$D" "$P" --discard --frames 1,9)" -eq 2 ] || fail "--frames past the path: want 2"
grep -q "frame 9 is outside" "$T/err.txt" || fail "--frames 1,9: unclear: $(cat "$T/err.txt")"
[ "$(code "$LDIR" truth "$S" "$P" -o "$T/x.exr" --frames 0x2)" -eq 2 ] || fail "truth --frames 0x2: want 2"
[ "$(code "$LDIR" eval "$T/a/f.%04d.exr" "$T/t/t.#.exr" --frames=1-)" -eq 2 ] || fail "eval --frames 1-: want 2"

# ---- the standard camera attributes reproject a truth frame's surface points onto their pixels ----
oiiotool --info -v "$T/t/t.0001.exr" > "$T/info.txt" && oiiotool --dumpdata "$T/t/t.0001.exr" > "$T/dump.txt" ||
  fail "oiiotool on t.0001.exr"
"$LDIR" -q render "$D" "$P" --mode sparse --frames 1 -o "$T/a/f.####.exr" || fail "render frame 1"
oiiotool --info -v "$T/a/f.0001.exr" | grep -q "worldToNDC:" || fail "render frame: no worldToNDC"
python3 - "$T/info.txt" "$T/dump.txt" <<'PY' || fail "worldToNDC / worldToCamera do not reproject the truth frame"
import re, sys
info = open(sys.argv[1]).read()
m = {k: [float(x) for x in re.search(k + r": (.*)", info).group(1).split(",")] for k in ("worldToNDC", "worldToCamera")}
w, h = (int(x) for x in re.search(r"(\d+) x +(\d+)", info).groups())
chans = re.search(r"channel list: (.*)", info).group(1).split(", ")
n = 0
for line in open(sys.argv[2]):
    g = re.match(r"\s*Pixel \((\d+), (\d+)\): (.*)", line)
    if not g: continue
    x, y, v = int(g.group(1)), int(g.group(2)), dict(zip(chans, map(float, g.group(3).split()[:len(chans)])))
    if v["A"] < 1: continue
    p = (v["P.X"], v["P.Y"], v["P.Z"], 1.0)
    row = lambda M: [sum(p[r] * M[4 * r + c] for r in range(4)) for c in range(4)]
    q, cpt = row(m["worldToNDC"]), row(m["worldToCamera"])
    if abs(q[0] / q[3] * w - (x + 0.5)) > 1e-3 or abs(q[1] / q[3] * h - (y + 0.5)) > 1e-3: sys.exit(1)
    if abs(cpt[2] - v["Z"]) > 1e-4 * v["Z"]: sys.exit(1)
    n += 1
sys.exit(0 if n > 100 else 1)
PY

# ---- PNG: sRGB with alpha, evaluates like the EXR frames ----
# (frames between the captured views: a frame on a view can be exact, PSNR inf)
OFF="$T/off.path"
printf 'res 64 48\nfov 30\norbit radius 3 height 0.5 from 7 step 11 frames 3\n' > "$OFF"
for ext in png exr; do
  "$LDIR" -q render "$D" "$OFF" --mode sparse -o "$T/p/f.####.$ext" || fail "render $ext"
  "$LDIR" -q truth "$S" "$OFF" -o "$T/p/t.####.$ext" || fail "truth $ext"
done
"$LDIR" -q eval "$T/p/f.####.png" "$T/p/t.####.png" --json - > "$T/png.json" 2> "$T/table.txt" ||
  fail "eval png --json -"
"$LDIR" -q eval "$T/p/f.####.exr" "$T/p/t.####.exr" --json - > "$T/exr.json" 2> /dev/null ||
  fail "eval exr --json -"
grep -q "psnr_cov" "$T/table.txt" || fail "--json -: the table is not on stderr"
python3 - "$T/png.json" "$T/exr.json" <<'PY' || fail "PNG and EXR frames evaluate differently"
import json, sys
p, x = (json.load(open(f)) for f in sys.argv[1:3])
a, b = p["summary"]["psnr_covered"]["mean"], x["summary"]["psnr_covered"]["mean"]
if a is None or b is None: sys.exit(1)  # no finite PSNR: the frames were not between views
ha, hb = p["summary"]["holes"]["mean"], x["summary"]["holes"]["mean"]
# 8-bit sRGB quantisation costs far less than 0.5 dB at these PSNRs; holes are the same pixels
sys.exit(0 if abs(a - b) < 0.5 and abs(ha - hb) < 1e-9 else 1)
PY
"$LDIR" -q render "$D" "$P" --mode sparse --frames 0 -o "$T/p16/f.####.png" --png-bits=16 || fail "--png-bits 16"
oiiotool --info "$T/p16/f.0000.png" | grep -q "uint16 png" || fail "--png-bits 16: not 16-bit"
[ "$(code "$LDIR" render "$D" "$P" -o "$T/x.####.exr" --hole-color 1,0,1)" -eq 2 ] || fail "--hole-color on EXR: want 2"
[ "$(code "$LDIR" render "$D" "$P" -o "$T/x.####.png" --hole-color 1,0)" -eq 2 ] || fail "--hole-color 1,0: want 2"

# ---- ldir sheet: truth and a frame, labelled, over their hole maps ----
"$LDIR" -q sheet -o "$T/sheet.png" "$T/t/t.0001.exr" sparse="$T/a/f.0001.exr" || fail "ldir sheet"
oiiotool --info "$T/sheet.png" > "$T/si.txt" || fail "sheet.png unreadable"
python3 - "$T/si.txt" <<'PY' || fail "sheet size: $(cat "$T/si.txt")"
import re, sys
w, h = (int(v) for v in re.search(r"(\d+) x +(\d+)", open(sys.argv[1]).read()).groups())
# two 64x48 columns and 4-pixel gaps: 2 * 64 + 3 * 4 wide; a label strip over 2 * 48 + 3 * 4
sys.exit(0 if w == 140 and h > 2 * 48 + 3 * 4 else 1)
PY
"$LDIR" -q render "$D" "$P" --mode sparse --frames 1 --res 32x24 -o "$T/small/f.####.exr" || fail "small render"
[ "$(code "$LDIR" sheet -o "$T/bad.png" "$T/t/t.0001.exr" "$T/small/f.0001.exr")" -eq 1 ] || fail "sheet of two sizes: want 1"
[ ! -e "$T/bad.png" ] || fail "a failed sheet left a file"
[ "$(code "$LDIR" sheet "$T/t/t.0001.exr" "$T/a/f.0001.exr")" -eq 2 ] || fail "sheet without -o: want 2"
"$LDIR" -q sheet -o - "$T/t/t.0001.exr" sparse="$T/a/f.0001.exr" > "$T/stdout.png" || fail "sheet -o -"
cmp -s "$T/stdout.png" "$T/sheet.png" || fail "sheet -o - differs from the file"
[ ! -e ./- ] || fail "sheet -o - wrote a file named -"

# ---- standard output, versions, flags ----
"$LDIR" render "$D" "$P" --mode sparse --discard --stats - --frames 1,2 > "$T/stats.txt" 2> /dev/null ||
  fail "--stats -"
[ "$(grep -c '^{"frame":' "$T/stats.txt")" -eq 2 ] || fail "--stats -: stdout is not the two JSON lines"
"$LDIR" --version > "$T/v.txt" || fail "--version"
grep -q '^ldir [0-9]' "$T/v.txt" && grep -q 'OpenImageIO [0-9]' "$T/v.txt" || fail "--version: $(cat "$T/v.txt")"
"$LDIR" prep --version | grep -q '^ldir [0-9]' || fail "ldir prep --version"
out=$("$LDIR" truth "$S" "$P" --frames 0 -o "$T/q.exr" -q) || fail "truth -q"
[ -z "$out" ] || fail "-q printed '$out'"
"$LDIR" render "$D" "$P" --mode sparse --discard --frames 1,2 -v 2> "$T/v.txt" > /dev/null || fail "render -v"
[ "$(grep -c '^render: frame [12] ' "$T/v.txt")" -eq 2 ] || fail "render -v: not a line per frame: $(cat "$T/v.txt")"
"$LDIR" -q render "$D" "$P" --mode sparse --discard --frames 1,2 > "$T/q.txt" 2>&1 || fail "render -q"
[ ! -s "$T/q.txt" ] || fail "render -q said: $(cat "$T/q.txt")"
"$LDIR" arc --radius=2 --focal=1 --edge=-0.5,1,0.5,1 --json | grep -q '"arcs":\[{' || fail "arc --opt=value"

# ---- the progress bar moves through every pass of prep (drawn on a terminal only: script(1)) ----
cp -r "$D" "$T/pds"
script -qec "\"$LDIR\" prep \"$T/pds\"" /dev/null < /dev/null > "$T/tty.txt" 2>&1 || fail "prep under script"
for stage in "prep 1/3 views" "prep 2/3 cut" "prep 3/3 coverage"; do
  tr '\r' '\n' < "$T/tty.txt" | grep -a "^$stage \[" | tail -1 | grep -Eq '\] ([0-9]+)/\1 ' ||
    fail "no finished progress bar for '$stage': $(tr '\r' '\n' < "$T/tty.txt" | grep -a '^prep' | tail -3)"
done

# ---- a write that cannot complete: exit 1, a message, nothing under the final name ----
# The file-size limit makes write(2) fail with EFBIG once a file would pass it (SIGXFSZ ignored),
# as a full disk does: the PNG writer once said "rendered", exit 0, with 0-byte frames.
for ext in png exr; do
  for cmd in render truth; do
    o="$T/full$cmd$ext"
    if [ $cmd = render ]; then set -- render "$D" "$P" --mode sparse; else set -- truth "$S" "$P"; fi
    (trap '' XFSZ; ulimit -f 2; exec "$LDIR" "$@" --res 256x192 -o "$o/f.####.$ext") > "$T/out.txt" 2> "$T/err.txt"
    rc=$?
    [ "$rc" -eq 1 ] || fail "$cmd .$ext over the size limit: exit $rc, want 1 ($(cat "$T/out.txt"))"
    grep -q "f.0000.$ext" "$T/err.txt" || fail "$cmd .$ext over the limit: message names no frame: $(cat "$T/err.txt")"
    [ -z "$(ls -A "$o" 2>/dev/null)" ] || fail "$cmd .$ext over the limit left: $(ls -lA "$o")"
  done
done
exit 0
