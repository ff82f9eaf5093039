#!/bin/sh
# faults.sh: nothing partial, ever (docs/robustness.md). SIGINT during a render, SIGTERM during a
# capture and a prep leave only complete files and no temporaries, and `render --resume` finishes
# the job with frames equal to a clean render; a full disk (a 2 MiB tmpfs; skipped with a notice
# when mount is not permitted) fails capture, render and prep with a message and keeps the
# previous state; a 10,000-frame render keeps its resident memory flat (FAULTS_SOAK=0 skips it).
# Env: LDIR (optimised binary), ROOT (the tree).
set -u
T=$(mktemp -d)
MNT="$T/full"
cleanup() {
  umount "$MNT" 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
fail() { echo "faults.sh: $*" >&2; exit 1; }
note() { echo "faults.sh: $*" >&2; }

# No writer's temporary name (".NAME.tmpPID[.EXT]", files or folders) anywhere under $1.
no_tmp() {
  left=$(find "$1" -name '.*.tmp*' 2>/dev/null | head -5)
  [ -z "$left" ] || fail "$2: temporary files left: $left"
}
# Every frame A..B of pattern $1 (oiiotool's '#' = 4 digits) decodes fully (pixels, not only
# the header: a truncated EXR has a valid header).
frames_complete() {
  oiiotool --frames "$2-$3" "$1" --printstats > "$T/stats.txt" 2>&1 || fail "$4: a frame in $2-$3 is broken"
}
# Checksum of every file under a folder, names included (previous state kept?).
tree_sum() { (cd "$1" && find . -type f | LC_ALL=C sort | xargs md5sum) }
# Run "$@" in the background; once `$READY` succeeds (polled every 0.05 s, at most 10 s: the
# start-up loads a hundred shared libraries, slow on a busy machine) wait $WAIT more seconds,
# send signal $SIG and wait; sets rc.
interrupt_run() {
  "$@" > "$T/out.txt" 2> "$T/err.txt" &
  pid=$!
  i=0
  while [ $i -lt 200 ] && kill -0 "$pid" 2>/dev/null && ! $READY; do sleep 0.05; i=$((i + 1)); done
  sleep "$WAIT"
  kill -"$SIG" "$pid" 2>/dev/null
  wait "$pid"
  rc=$?
}
# The process catches $SIG (Linux: the SigCgt mask of /proc/PID/status).
catches() {
  case $SIG in INT) n=2 ;; TERM) n=15 ;; *) fail "catches: signal $SIG" ;; esac
  mask=$(awk '/^SigCgt:/ { print $2 }' "/proc/$pid/status" 2>/dev/null)
  [ -n "$mask" ] && [ $(( (0x$mask >> (n - 1)) & 1 )) -eq 1 ]
}
first_frame() { [ -n "$(ls "$T/int" 2>/dev/null)" ]; }
first_view() { [ -n "$(find "$T" -path "*/.bigds.tmp*/dense/*.exr" 2>/dev/null | head -1)" ]; }

D="$T/ds"
"$LDIR" --quiet capture "$ROOT/scenes/test_sphere.scene" -o "$D" || fail "capture failed"

# ---- SIGINT during a render, then --resume ----------------------------------------------------
N=200
printf 'res 64 48\nfov 30\norbit radius 3.5 height 0.5 from 0 step 1 frames %d\n' $N > "$T/orbit.path"
R="--mode dense --res 320x240"
# shellcheck disable=SC2086
"$LDIR" --quiet render "$D" "$T/orbit.path" $R -o "$T/clean/f.####.exr" || fail "clean render"
SIG=INT WAIT=0.5 READY=first_frame
# shellcheck disable=SC2086
interrupt_run "$LDIR" --quiet render "$D" "$T/orbit.path" $R -o "$T/int/f.####.exr"
m=$(ls "$T/int" | grep -c '^f\.[0-9]*\.exr$')
if [ "$m" -ge $N ]; then
  note "render finished before the signal (rc $rc): machine too fast, interruption not exercised"
else
  [ "$rc" -eq 1 ] || fail "interrupted render: exit $rc, expected 1"
  grep -q "interrupted" "$T/err.txt" || fail "interrupted render: no 'interrupted' message"
  [ "$m" -gt 0 ] || fail "interrupted render: no frame written"
  # frames are written in order: exactly 0..m-1 exist
  [ -f "$T/int/f.$(printf %04d $((m - 1))).exr" ] || fail "interrupted render: frames not 0..$((m - 1))"
  frames_complete "$T/int/f.#.exr" 0 $((m - 1)) "interrupted render"
  echo "faults.sh: render interrupted after $m of $N frames" >&2
fi
no_tmp "$T/int" "interrupted render"
# shellcheck disable=SC2086
"$LDIR" --quiet render "$D" "$T/orbit.path" $R -o "$T/int/f.####.exr" --resume || fail "--resume"
[ "$(ls "$T/int" | wc -l)" -eq $N ] || fail "--resume: expected exactly $N files"
oiiotool --frames 0-$((N - 1)) "$T/int/f.#.exr" "$T/clean/f.#.exr" --diff > "$T/diff.txt" 2>&1 ||
  fail "resumed frames differ from a clean render ($(grep -m1 -B3 FAILURE "$T/diff.txt" | head -1))"

# ---- SIGTERM during a capture: no dataset, no temporary folder --------------------------------
sed 's/res 64 48 dense 16/res 200 150 dense 360/' "$ROOT/scenes/test_sphere.scene" > "$T/big.scene"
SIG=TERM WAIT=0.3 READY=first_view
interrupt_run "$LDIR" --quiet capture "$T/big.scene" -o "$T/bigds"
if [ "$rc" -eq 0 ]; then
  note "capture finished before the signal: interruption not exercised"
else
  [ "$rc" -eq 1 ] || fail "interrupted capture: exit $rc, expected 1"
  grep -q "interrupted" "$T/err.txt" || fail "interrupted capture: no 'interrupted' message"
  [ -e "$T/bigds" ] && fail "interrupted capture left a dataset"
fi
no_tmp "$T" "interrupted capture"

# ---- SIGTERM during a prep: the previous adaptive/ is kept whole ------------------------------
sed 's/res 64 48 dense 16/res 200 150 dense 96/' "$ROOT/scenes/test_sphere.scene" > "$T/p.scene"
"$LDIR" --quiet capture "$T/p.scene" -o "$T/pds" || fail "capture for prep"
"$LDIR" --quiet prep "$D" || fail "prep of the small dataset"
cp -r "$D/adaptive" "$T/pds/adaptive" # a stand-in previous result: prep replaces it whole
before=$(tree_sum "$T/pds/adaptive")
SIG=TERM WAIT=0.5 READY=catches
interrupt_run "$LDIR" --quiet prep "$T/pds"
if [ "$rc" -eq 0 ]; then
  note "prep finished before the signal: interruption not exercised"
  "$LDIR" --quiet render "$T/pds" "$ROOT/paths/tiny.path" --discard || fail "dataset unusable after prep"
else
  [ "$rc" -eq 1 ] || fail "interrupted prep: exit $rc, expected 1"
  grep -q "interrupted" "$T/err.txt" || fail "interrupted prep: no 'interrupted' message"
  [ "$(tree_sum "$T/pds/adaptive")" = "$before" ] || fail "interrupted prep changed the old adaptive/"
  no_tmp "$T/pds" "interrupted prep (exit $rc)"
fi

# ---- a full disk ------------------------------------------------------------------------------
mkdir -p "$MNT"
if ! mount -t tmpfs -o size=2m tmpfs "$MNT" 2>/dev/null; then
  note "cannot mount a tmpfs (not root?): ENOSPC checks skipped"
else
  # capture: a 20 MB dataset cannot fit; an older dataset replaced with --force is kept
  "$LDIR" --quiet capture "$ROOT/scenes/test_sphere.scene" -o "$MNT/ds" || fail "capture on tmpfs"
  before=$(tree_sum "$MNT/ds")
  "$LDIR" --quiet capture "$T/p.scene" -o "$MNT/ds" --force 2> "$T/err.txt"
  rc=$?
  [ "$rc" -eq 1 ] || fail "capture on a full disk: exit $rc, expected 1"
  grep -qi "space" "$T/err.txt" || fail "capture on a full disk: message does not say so: $(cat "$T/err.txt")"
  [ "$(tree_sum "$MNT/ds")" = "$before" ] || fail "capture on a full disk changed the old dataset"
  no_tmp "$MNT" "capture on a full disk"
  [ "$(ls -A "$MNT")" = "ds" ] || fail "capture on a full disk left: $(ls -A "$MNT")"

  # render: frames until the disk is full; the failing one is absent, the earlier ones whole
  # shellcheck disable=SC2086
  "$LDIR" --quiet render "$MNT/ds" "$T/orbit.path" $R -o "$MNT/out/f.####.exr" 2> "$T/err.txt"
  rc=$?
  [ "$rc" -eq 1 ] || fail "render on a full disk: exit $rc, expected 1"
  grep -qi "space" "$T/err.txt" || fail "render on a full disk: message does not say so: $(cat "$T/err.txt")"
  m=$(ls "$MNT/out" | grep -c '^f\.[0-9]*\.exr$')
  grep -q "f.$(printf %04d $m).exr" "$T/err.txt" || fail "render on a full disk: message does not name frame $m"
  [ "$m" -gt 0 ] && frames_complete "$MNT/out/f.#.exr" 0 $((m - 1)) "render on a full disk"
  no_tmp "$MNT" "render on a full disk"
  echo "faults.sh: full disk after $m frames: $(head -1 "$T/err.txt")" >&2
  rm -rf "$MNT/out"

  # prep: a previous adaptive/ is kept when the new one cannot be written
  "$LDIR" --quiet prep "$MNT/ds" || fail "prep on tmpfs"
  before=$(tree_sum "$MNT/ds/adaptive")
  dd if=/dev/zero of="$MNT/filler" bs=4096 2>/dev/null # until ENOSPC
  "$LDIR" --quiet prep "$MNT/ds" 2> "$T/err.txt"
  rc=$?
  [ "$rc" -eq 1 ] || fail "prep on a full disk: exit $rc, expected 1"
  grep -qi "space" "$T/err.txt" || fail "prep on a full disk: message does not say so: $(cat "$T/err.txt")"
  [ "$(tree_sum "$MNT/ds/adaptive")" = "$before" ] || fail "prep on a full disk changed adaptive/"
  no_tmp "$MNT" "prep on a full disk"
  rm -f "$MNT/filler"
  umount "$MNT"
fi

# ---- soak: 10,000 frames, resident memory flat ------------------------------------------------
if [ "${FAULTS_SOAK:-1}" != 0 ]; then
  printf 'res 64 48\nfov 30\norbit radius 3.5 height 0.5 from 0 step 0.108 frames 10000\n' > "$T/soak.path"
  CACHE=""
  "$LDIR" render --help | grep -q -- "--cache-mb" && CACHE="--cache-mb 4"
  # shellcheck disable=SC2086
  "$LDIR" --quiet render "$D" "$T/soak.path" --mode dense --res 320x240 --discard $CACHE &
  pid=$!
  : > "$T/rss.txt"
  while kill -0 "$pid" 2>/dev/null; do
    awk '/^RssAnon:/ { print $2 }' "/proc/$pid/status" >> "$T/rss.txt" 2>/dev/null
    sleep 0.05
  done
  wait "$pid" || fail "soak render failed"
  # second quarter vs last quarter of the samples (the first is the warm-up: the cache filling,
  # the image plugin loading): the peak of the anonymous resident memory (what a
  # leak grows; file-backed pages of the libraries, which the image plugin maps on first use,
  # are not) must not grow by more than 5 % (the per-frame records of `ldir render`, about 160 B
  # each, give some 1 %; docs/robustness.md)
  awk -v cache="${CACHE:-none}" '
    $1 > 0 { v[n++] = $1 }
    END {
      if (n < 8) { print "faults.sh: soak: only " n " RSS samples, too short to judge" > "/dev/stderr"; exit 0 }
      q = int(n / 4); a = 0; b = 0
      for (i = q; i < 2 * q; i++) if (v[i] > a) a = v[i]
      for (i = n - q; i < n; i++) if (v[i] > b) b = v[i]
      printf "faults.sh: soak 10000 frames (cache %s): %d samples, peak RssAnon second quarter %d kB, last quarter %d kB (%+.2f%%)\n", cache, n, a, b, 100 * (b - a) / a > "/dev/stderr"
      exit !(b <= a * 1.05)
    }' "$T/rss.txt" || fail "soak: resident memory grew"
fi
exit 0
