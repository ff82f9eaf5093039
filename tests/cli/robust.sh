#!/bin/sh
# robust.sh: what an adversarial run tried (issue 21), each case with the outcome docs/robustness.md
# promises: inputs that are not regular files, truncated frames under --resume, writers asked to
# replace a device, a full stdout. Env: LDIR (optimised binary), ROOT (the tree).
set -u
: "${LDIR:?set LDIR to the ldir binary}" "${ROOT:?set ROOT to the repository}"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT INT TERM
fail() { echo "robust.sh: $*" >&2; exit 1; }
P="$ROOT/paths/tiny.path"
SCENE="$ROOT/scenes/test_sphere.scene"
# run STATUS PATTERN CMD...: CMD must exit STATUS within 60 s (a hang is killed and fails) and, when
# PATTERN is not empty, say PATTERN on stderr
run() {
  want=$1; msg=$2; shift 2
  timeout -s KILL 60 "$@" > "$T/out" 2> "$T/err"
  got=$?
  [ "$got" -eq "$want" ] || fail "'$*' exited $got, want $want: $(cat "$T/err")"
  [ -z "$msg" ] || grep -q -- "$msg" "$T/err" || fail "'$*' stderr lacks '$msg': $(cat "$T/err")"
}

"$LDIR" --quiet capture "$SCENE" -o "$T/ds" || fail "capture failed"
"$LDIR" --quiet prep "$T/ds" || fail "prep failed"

# --- 2. only regular files are read: a view that is /dev/zero or a FIFO fails at once ---------
cp -r "$T/ds" "$T/zero"
rm "$T/zero/dense/0000.exr" && ln -s /dev/zero "$T/zero/dense/0000.exr"
cp -r "$T/ds" "$T/fifo"
rm "$T/fifo/dense/0000.exr" && mkfifo "$T/fifo/dense/0000.exr"
for d in zero fifo; do
  case $d in zero) what="a character device";; fifo) what="a FIFO";; esac
  for m in dense sparse splat mesh; do
    run 1 "dense/0000.exr: not a regular file ($what)" \
      "$LDIR" --quiet render "$T/$d" "$P" --mode $m -o "$T/r$d$m/f.####.exr"
  done
  # adaptive mode reads the prepped patches, not the views; but its adaptive/ was made from
  # other views (the fingerprint holds each view's size), so it stops at once too
  run 1 "adaptive: was prepped from other data" "$LDIR" --quiet render "$T/$d" "$P" --mode adaptive \
    -o "$T/r$d/f.####.exr"
  run 1 "dense/0000.exr: not a regular file ($what)" "$LDIR" --quiet prep "$T/$d"
done
mkfifo "$T/fifo.scene" "$T/fifo.path"
run 1 "fifo.scene: not a regular file (a FIFO)" "$LDIR" --quiet capture "$T/fifo.scene" -o "$T/n1"
run 1 "fifo.path: not a regular file (a FIFO)" "$LDIR" --quiet truth "$SCENE" "$T/fifo.path" -o "$T/n2/f.exr"
printf 'name m\nmaterial g color 0.5 0.5 0.5\nmesh /dev/zero material g\nrig circle radius 3 height 0.5 fov 30 res 64 48 dense 4 sparse_every 2\n' > "$T/zmesh.scene"
run 1 "/dev/zero: not a regular file (a character device)" \
  "$LDIR" --quiet capture "$T/zmesh.scene" -o "$T/n3"
[ ! -e "$T/n1" ] && [ ! -e "$T/n2" ] && [ ! -e "$T/n3" ] || fail "a failed run left output"

# --- 4. --resume renders a frame again unless it reads back whole ------------------------------
for ext in exr png; do
  R="$T/res$ext"
  "$LDIR" --quiet render "$T/ds" "$P" --mode dense -o "$R/clean/f.####.$ext" || fail "render $ext"
  cp -r "$R/clean" "$R/cut"
  half=$(( $(wc -c < "$R/clean/f.0001.$ext") / 2 ))
  head -c $half "$R/clean/f.0001.$ext" > "$R/cut/f.0001.$ext"     # cut short: the header still reads
  head -c 100 "$R/clean/f.0002.$ext" > "$R/cut/f.0002.$ext"
  run 0 "f.0001.$ext is not a whole frame" "$LDIR" render "$T/ds" "$P" --mode dense \
    -o "$R/cut/f.####.$ext" --resume --stats "$R/stats.jsonl"
  [ "$(wc -l < "$R/stats.jsonl")" -eq 2 ] && grep -q '"frame":1' "$R/stats.jsonl" &&
    grep -q '"frame":2' "$R/stats.jsonl" || fail "$ext: --resume did not render exactly frames 1 and 2"
  for k in 0000 0001 0002 0003; do
    idiff -q -fail 0 "$R/clean/f.$k.$ext" "$R/cut/f.$k.$ext" >/dev/null || fail "$ext: frame $k differs"
  done
done
# a frame of another size is not this render's: rendered again
"$LDIR" --quiet render "$T/ds" "$P" --mode dense --res 32x24 -o "$T/ressize/f.####.exr" --frames 0-0 ||
  fail "render 32x24"
run 0 "not a frame of this render" "$LDIR" render "$T/ds" "$P" --mode dense -o "$T/ressize/f.####.exr" \
  --resume --frames 0-0
idiff -q -fail 0 "$T/resexr/clean/f.0000.exr" "$T/ressize/f.0000.exr" >/dev/null || fail "resized frame kept"

# --- 5. writers replace only regular files; '-' is stdout --------------------------------------
# (symlinks to /dev/null and FIFOs inside $T: a writer that wrongly replaces them harms nothing)
W="$T/w"
mkdir -p "$W"
mkfifo "$W/fifo.json"
ln -s /dev/null "$W/null.json"
ln -s /dev/null "$W/f.0001.exr"
E="$T/resexr/clean/f.####.exr"
run 1 "fifo.json: not a regular file (a FIFO): refusing to replace it" \
  "$LDIR" --quiet eval "$E" "$E" --json "$W/fifo.json"
[ -s "$T/out" ] && fail "eval wrote its table before refusing --json"
run 1 "null.json: not a regular file (a character device)" "$LDIR" --quiet eval "$E" "$E" --json "$W/null.json"
run 1 "f.0001.exr: not a regular file (a character device)" \
  "$LDIR" --quiet render "$T/ds" "$P" --mode dense -o "$W/f.####.exr" --frames 1-1
run 1 "f.0001.exr: not a regular file (a character device)" \
  "$LDIR" --quiet truth "$SCENE" "$P" -o "$W/f.####.exr" --frames 1-1
run 1 "fifo.json: not a regular file (a FIFO)" \
  "$LDIR" --quiet render "$T/ds" "$P" --mode dense -o "$W/g.####.exr" --stats "$W/fifo.json"
[ ! -e "$W/g.0000.exr" ] || fail "render wrote frames before refusing --stats"
[ -p "$W/fifo.json" ] && [ -L "$W/null.json" ] && [ -L "$W/f.0001.exr" ] || fail "a writer replaced a non-file"
[ "$(ls -A "$W" | wc -l)" -eq 3 ] || fail "writers left files: $(ls -A "$W")"
run 0 "" "$LDIR" --quiet eval "$E" "$E" --json -
grep -q '^{"render":' "$T/out" && ! grep -q "^summary" "$T/out" || fail "eval --json - is not the JSON alone"
run 0 "" "$LDIR" --quiet render "$T/ds" "$P" --mode dense -o "$W/s.####.exr" --frames 2-3 --stats -
[ "$(grep -c '^{"frame":' "$T/out")" -eq 2 ] || fail "render --stats - did not print two lines"

# --- 7. a render checks the views its mode reads before its first frame ------------------------
cp -r "$T/ds" "$T/bad7"
echo "not an image" > "$T/bad7/dense/0004.exr"   # azimuth 90: frame 0 does not need it
for m in dense sparse; do
  run 1 "dense/0004.exr: checksum mismatch (index says" "$LDIR" --quiet render "$T/bad7" "$P" --mode $m -o "$T/r7$m/f.####.exr"
  [ ! -e "$T/r7$m" ] || fail "$m: frames written before the bad view was found: $(ls "$T/r7$m")"
done

# adaptive/ is bound to the dataset it was prepped from: another scene on the same rig is refused
sed 's/radius 0.5 material check/radius 0.3 material check/' "$SCENE" > "$T/other.scene"
"$LDIR" --quiet capture "$T/other.scene" -o "$T/other" || fail "capture other"
cp -r "$T/ds/adaptive" "$T/other/adaptive"
run 1 "other/adaptive: was prepped from other data" "$LDIR" --quiet render "$T/other" "$P" -o "$T/r7o/f.####.exr"
[ ! -e "$T/r7o" ] || fail "frames of another scene's adaptive/ were written"
cp -r "$T/ds" "$T/dscopy"                       # a copy of the folder keeps its binding
run 0 "" "$LDIR" --quiet render "$T/dscopy" "$P" -o "$T/r7c/f.####.exr"

# a patch store with 48 inverted bytes in its pixels: refused by its checksum, no frame
cp -r "$T/ds" "$T/flip"
python3 -c 'import sys
p = sys.argv[1]; b = bytearray(open(p, "rb").read())
for k in range(100, 148): b[k] ^= 0xff
open(p, "wb").write(b)' "$T/flip/adaptive/patches.bin" || fail "could not flip bytes"
run 1 "adaptive/patches.bin: checksum mismatch (index says" "$LDIR" --quiet render "$T/flip" "$P" -o "$T/r7f/f.####.exr"
[ ! -e "$T/r7f" ] || fail "frames rendered from a damaged patch store"
# the same dataset captured again after prep (here uncompressed: other bytes, same scene and rig)
cp -r "$T/ds" "$T/again"
"$LDIR" --quiet capture "$SCENE" -o "$T/again" --force --compression none || fail "capture again"
cp -r "$T/ds/adaptive" "$T/again/adaptive"
run 1 "again/adaptive: view 0 (dense/0000.exr) is not the one prep read (checksum .*): the dataset was captured or imported again after prep" \
  "$LDIR" --quiet render "$T/again" "$P" -o "$T/r7a/f.####.exr"
[ ! -e "$T/r7a" ] || fail "frames rendered from an adaptive/ older than its views"

# --- 8. numbers outside physical ranges, non-UTF-8 text, a capture that sees nothing -----------
rig='rig circle radius 3 height 0.5 fov 30 res 64 48 dense 4 sparse_every 2'
bad8() { # SCENE-TEXT PATTERN: capture must exit 1, say PATTERN, leave no dataset
  printf '%b' "$1" > "$T/b8.scene"
  run 1 "$2" "$LDIR" --quiet capture "$T/b8.scene" -o "$T/b8"
  [ ! -e "$T/b8" ] && [ -z "$(ls -A "$T" | grep '^\.b8\.tmp')" ] || fail "a refused capture left a dataset"
}
mat='material m color 0.9 0.9 0.9\n'
bad8 "${mat}sphere center 0 0.5 0 radius 1e308 material m\n$rig\n" "b8.scene:2: sphere radius 1e+308 is not in"
bad8 "${mat}sphere center 0 0.5 0 radius 0.5 material m\n${rig%% fov*} fov 1e-300 res 64 48 dense 4 sparse_every 2\n" \
  "b8.scene:3: rig fov 1e-300 is not in"
bad8 "name caf\0351\n${mat}sphere center 0 0.5 0 radius 0.5 material m\n$rig\n" "b8.scene:1: not UTF-8 text (byte 0xe9)"
bad8 "${mat}sphere center 0 0.5 0 radius 0.001 material m\n$rig\n" "b8.scene: no view sees anything"
bad8 "${mat}sphere center 0 900 0 radius 0.5 material m\n$rig\n" "b8.scene: no view sees anything"

# --- 9. messages keep the input's place --------------------------------------------------------
printf 'name m\nmaterial g color 0.5 0.5 0.5\nmesh /etc/passwd material g\n%s\n' "$rig" > "$T/m9.scene"
run 1 "m9.scene:3: mesh: /etc/passwd: cannot import mesh" "$LDIR" --quiet capture "$T/m9.scene" -o "$T/n9"
printf 'res 16384 4096\nfov 30\norbit radius 3 height 0.5 from 0 step 90 frames 2\n' > "$T/big.path"
run 1 "big.path:3: frame 0: ldi_cam_guard: guard band" \
  "$LDIR" --quiet render "$T/ds" "$T/big.path" --mode dense --discard
hashes=$(printf '%05000d' 0 | tr 0 '#')
run 1 "\.\.\..*#\.exr: path too long" "$LDIR" --quiet render "$T/ds" "$P" --mode dense -o "$T/p9/$hashes.exr"

# --- 11. a failed write to stdout is a failure (GNU close_stdout) -------------------------------
[ -c /dev/full ] || fail "no /dev/full on this machine"
full() { # PATTERN CMD...: CMD with stdout on /dev/full must exit 1 and say why
  msg=$1; shift
  "$@" > /dev/full 2> "$T/err"; got=$?
  [ "$got" -eq 1 ] || fail "'$*' > /dev/full exited $got, want 1"
  grep -q "$msg" "$T/err" || fail "'$*' > /dev/full: stderr lacks '$msg': $(cat "$T/err")"
}
nospace="cannot write to stdout: No space left on device"
full "$nospace" "$LDIR" --help
full "$nospace" "$LDIR" render --help
full "$nospace" "$LDIR" arc --radius 3 --focal 1 --edge 0,0,1,1 --json
full "$nospace" "$LDIR" render "$T/ds" "$P" --mode dense --discard
full "No space left on device" "$LDIR" --quiet eval "$E" "$E" --json -
"$LDIR" --help > /dev/null || fail "--help to /dev/null failed"

echo "robust.sh: ok"
