#!/bin/sh
# eval.sh: `ldir eval` on tiny EXR/PNG sequences made with oiiotool: JSON keys and values, frame
# discovery, NaN flagging, exit codes (1 = bad or missing file, 2 = usage).
# Env: LDIR = the optimised ldir binary, ROOT = the repository.
set -u
: "${LDIR:?LDIR must name the ldir binary}"
command -v oiiotool >/dev/null 2>&1 || { echo "eval.sh: oiiotool (openimageio-tools) is needed"; exit 1; }
T=$(mktemp -d "${TMPDIR:-/tmp}/ldir_cli_eval.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT INT TERM
fail() { echo "eval.sh: $*"; exit 1; }

# frame: colour R G B, coverage A, depth Z, size WxH (row 0 at the top)
mk() { # FILE R G B A Z [SIZE]
  oiiotool --pattern "constant:color=$2,$3,$4,$5,$6" "${7:-8x4}" 5 --chnames R,G,B,A,Z -o "$1" ||
    fail "oiiotool could not write $1"
}
cd "$T" || exit 1
for k in 0 1 2; do mk "t.000$k.exr" 0.5 0.5 0.5 1 2; done
mk r.0000.exr 0.6 0.6 0.6 1 2     # +0.1 on every channel: PSNR 20 dB
cp t.0001.exr r.0001.exr          # identical
mk r.0002.exr 0.5 0.5 0.5 1 2.2   # same colour, depth 10% off: every pixel the wrong surface

# 1. automatic frame discovery, table on stdout, JSON report
"$LDIR" --quiet eval 'r.####.exr' 't.####.exr' --json rep.json > table.txt || fail "eval failed ($?)"
[ -s rep.json ] || fail "no JSON written"
grep -q '^ *summary over 3 frames' table.txt || fail "table does not summarise 3 frames"
for key in '"frames":\[' '"summary":{' '"frame":0' '"psnr_covered":' '"psnr_frame":' '"ssim":' \
           '"holes":' '"wrong_surface":' '"extra":' '"nonfinite":' '"identical_covered":true' \
           '"median":' '"completeness":null'; do
  grep -q "$key" rep.json || fail "JSON lacks $key"
done
grep -qi 'nan\|inf' rep.json && fail "JSON contains NaN/inf (not valid JSON)"
if command -v python3 >/dev/null 2>&1; then
  python3 -c 'import json,sys; json.load(open(sys.argv[1]))' rep.json || fail "JSON does not parse"
fi
# frame 0: 20 dB; frame 2: wrong_surface 1
p0=$(sed -n 's/.*"frame":0,[^}]*"psnr_covered":\([-0-9.e]*\),.*/\1/p' rep.json)
awk -v p="$p0" 'BEGIN { exit !(p > 19.999 && p < 20.001) }' || fail "frame 0 PSNR is '$p0', want 20"
w2=$(sed -n 's/.*"frame":2,[^}]*"wrong_surface":\([-0-9.e]*\),.*/\1/p' rep.json)
[ "$w2" = 1 ] || fail "frame 2 wrong_surface is '$w2', want 1"
grep -q '"summary":{"frames":3' rep.json || fail "summary is not over 3 frames"

# 2. --frames selects; a NaN frame is flagged, not averaged
oiiotool --pattern constant:color=-1,0.5,0.5,1,2 2x2 5 --powc 0.5,1,1,1,1 \
  --pattern constant:color=0.6,0.6,0.6,1,2 8x4 5 --paste +1+1 --chnames R,G,B,A,Z -o n.0001.exr ||
  fail "oiiotool could not write the NaN frame"
"$LDIR" --quiet eval 'n.####.exr' 't.####.exr' --frames 1-1 --json nan.json > /dev/null 2>&1 ||
  fail "eval of a NaN frame failed"
grep -q '"nonfinite":4' nan.json || fail "4 NaN pixels not counted"
grep -q '"flagged":true' nan.json || fail "NaN frame not flagged"
pn=$(sed -n 's/.*"psnr_covered":\([-0-9.e]*\),.*/\1/p' nan.json | head -n 1)
awk -v p="$pn" 'BEGIN { exit !(p > 19.999 && p < 20.001) }' || fail "NaN pixels leak into PSNR ('$pn')"

# 3. PNG frames: no Z, wrong_surface null; without alpha their coverage is unknown: refused
oiiotool --pattern constant:color=0.5,0.5,0.5,1 8x4 4 -o a.0000.png || fail "oiiotool png"
cp a.0000.png b.0000.png
"$LDIR" --quiet eval 'a.####.png' 'b.####.png' --json png.json > /dev/null || fail "PNG eval failed"
grep -q '"wrong_surface":null' png.json || fail "PNG wrong_surface is not null"
oiiotool --pattern constant:color=0.5,0.5,0.5 8x4 3 -o c.0000.png || fail "oiiotool png"
"$LDIR" --quiet eval 'c.####.png' 'b.####.png' > /dev/null 2> err.txt
rc=$?
[ "$rc" -eq 1 ] || fail "PNG without alpha: exit $rc, want 1"
grep -q 'c.0000.png: no alpha' err.txt || fail "PNG without alpha: unclear message: $(cat err.txt)"

# 4. errors: exit 1 with the file named; usage exit 2
expect() { # STATUS PATTERN-IN-STDERR CMD...
  want=$1; msg=$2; shift 2
  "$@" > /dev/null 2> err.txt
  got=$?
  [ "$got" -eq "$want" ] || fail "'$*' exited $got, want $want ($(cat err.txt))"
  [ -z "$msg" ] || grep -q "$msg" err.txt || fail "'$*' stderr lacks '$msg': $(cat err.txt)"
}
expect 1 'r.0003.exr: no such file' "$LDIR" eval 'r.####.exr' 't.####.exr' --frames 0-3
mk t.0004.exr 0.5 0.5 0.5 1 2 8x5
cp r.0000.exr r.0004.exr
expect 1 'r.0004.exr: 8x4 but the truth t.0004.exr is 8x5' \
  "$LDIR" eval 'r.####.exr' 't.####.exr' --frames 4
oiiotool --pattern constant:color=0.5,0.5,0.5,1 8x4 4 --chnames R,G,B,A -o r.0005.exr || fail oiiotool
cp t.0000.exr t.0005.exr
expect 1 'r.0005.exr: no channel Z' "$LDIR" eval 'r.####.exr' 't.####.exr' --frames 5
expect 1 'no frames found' "$LDIR" eval 'none.####.exr' 't.####.exr'
expect 1 'no such dataset' "$LDIR" eval 'r.####.exr' 't.####.exr' --frames 0 --dataset "$T/nope"
rm -f fail.json
expect 1 '' "$LDIR" eval 'r.####.exr' 't.####.exr' --frames 0-9 --json fail.json
[ -e fail.json ] && fail "a JSON report was written for a failed run"
expect 2 'unknown option' "$LDIR" eval 'r.####.exr' 't.####.exr' --bogus
expect 2 'needs RENDER_PATTERN' "$LDIR" eval 'r.####.exr'
expect 2 'frames' "$LDIR" eval 'r.####.exr' 't.####.exr' --frames 3-1
expect 2 'needs a value' "$LDIR" eval 'r.####.exr' 't.####.exr' --json
expect 0 '' "$LDIR" eval --help
exit 0
