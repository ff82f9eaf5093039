#!/bin/sh
# ldir-gather.sh: the gather step of a sharded `ldir render` (docs/sharding.md).
#
#   ldir-gather.sh PATTERN FRAMES [--stats-glob GLOB] [--summary FILE] [--quiet]
#
# FRAMES is N (frames 0..N-1) or A-B (inclusive), the frames the shards were asked for.
# 1. every frame file (PATTERN's placeholder = the frame number, as frames_name: ####, @@@@, a
#    lone #, %04d; none = NAME.####.EXT) exists and reads (oiiotool --info), and all have one
#    resolution;
# 2. the per-chunk stats files (GLOB, JSON lines of `ldir render --stats`) are merged: one line
#    per frame (a frame seen twice, e.g. after a resume, counts once: the last line), and a summary
#    {"frames","files_ok","w","h","stats_frames","ms_total":{"median","min","max","mean"}} is
#    printed on stdout (and written to FILE with --summary). Pure sh + awk: no python needed.
# Exit 0 when every frame is there and reads; 1 with the missing or unreadable frames named on
# stderr; 2 on usage errors.
set -u
me=ldir-gather.sh
usage() { echo "usage: $me PATTERN N|A-B [--stats-glob GLOB] [--summary FILE] [--quiet]" >&2; exit 2; }
[ $# -ge 2 ] || usage
pattern=$1
frames=$2
shift 2
glob=""
summary=""
quiet=0
while [ $# -gt 0 ]; do
  case "$1" in
    --stats-glob) [ $# -ge 2 ] || usage; glob=$2; shift 2 ;;
    --summary) [ $# -ge 2 ] || usage; summary=$2; shift 2 ;;
    --quiet) quiet=1; shift ;;
    -h|--help) usage ;;
    *) echo "$me: unknown option '$1'" >&2; usage ;;
  esac
done
case "$frames" in
  *[!0-9-]*|"") echo "$me: FRAMES must be N or A-B, got '$frames'" >&2; exit 2 ;;
  *-*) fa=${frames%%-*}; fb=${frames#*-} ;;
  *) fa=0; fb=$((frames - 1)) ;;
esac
case "$fa$fb" in *[!0-9]*|"") echo "$me: FRAMES must be N or A-B, got '$frames'" >&2; exit 2 ;; esac
[ "$fa" -le "$fb" ] || { echo "$me: no frames in '$frames'" >&2; exit 2; }
command -v oiiotool >/dev/null 2>&1 || { echo "$me: oiiotool (openimageio-tools) is needed" >&2; exit 1; }

T=$(mktemp -d "${TMPDIR:-/tmp}/ldir_gather.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT INT TERM

# the frame names, exactly as frames_name makes them (src/core/frames.c, docs/conventions.md):
# the last placeholder of '@' runs (a digit each), '#' alone (4 digits), '#' runs (a digit each)
# and %d/%0Nd; none: NAME.####.EXT; %% is a literal %
awk -v p="$pattern" -v a="$fa" -v b="$fb" 'BEGIN {
  s = 0; l = 0; w = 4; n = length(p)
  for (i = 1; i <= n; i++) {
    c = substr(p, i, 1)
    if (c == "%" && substr(p, i + 1, 1) == "%") { i++; continue }
    if (c == "#" || c == "@") {
      j = i; while (j <= n && substr(p, j, 1) == c) j++
      s = i; l = j - i; w = (c == "#" && l == 1) ? 4 : l; i = j - 1
    } else if (c == "%" && match(substr(p, i), /^%0?[0-9]?[0-9]?d/)) {
      s = i; l = RLENGTH; w = substr(p, i + 1, l - 2) + 0; i += l - 1
    }
  }
  if (!s) {                                   # none: NAME.####.EXT (the dot after the last slash)
    k = 0; for (i = 1; i <= n; i++) if (substr(p, i, 1) == "/") k = i
    dot = 0; for (i = k + 1; i <= n; i++) if (substr(p, i, 1) == ".") dot = i
    if (dot) { pre = substr(p, 1, dot - 1); post = substr(p, dot) } else { pre = p; post = "" }
    pre = pre "."
  } else { pre = substr(p, 1, s - 1); post = substr(p, s + l) }
  gsub(/%%/, "%", pre); gsub(/%%/, "%", post)
  for (f = a; f <= b; f++) printf "%d\t%s%s%s\n", f, pre, sprintf("%0" w "d", f), post
}' > "$T/names" || exit 1

# 1. existence, then readability: one oiiotool --info over every present frame (OIIO starts in
#    about 0.3 s, so one call per frame would dominate); only if that fails, one call per frame
#    to name the unreadable ones.
missing=0
unreadable=0
: > "$T/present"
while IFS="	" read -r k f; do
  if [ -f "$f" ]; then
    printf '%s\n' "$f" >> "$T/present"
  else
    echo "$me: frame $k: $f: missing" >&2
    missing=$((missing + 1))
  fi
done < "$T/names"
: > "$T/info"
if [ -s "$T/present" ] && ! xargs -d '\n' oiiotool --info < "$T/present" > "$T/info" 2> /dev/null; then
  : > "$T/info"
  while IFS="	" read -r k f; do
    [ -f "$f" ] || continue
    if oiiotool --info "$f" > "$T/one" 2>&1; then
      cat "$T/one" >> "$T/info"
    else
      echo "$me: frame $k: $f: does not read: $(tr '\n' ' ' < "$T/one")" >&2
      unreadable=$((unreadable + 1))
    fi
  done < "$T/names"
fi
# "out/f.0000.exr :  148 x  111, 5 channel, float openexr" -> 148x111
sed -n 's/.*: *\([0-9][0-9]*\) x *\([0-9][0-9]*\), [0-9]* channel.*/\1x\2/p' "$T/info" > "$T/sizes"
nframes=$((fb - fa + 1))
ok=$((nframes - missing - unreadable))
sizes=$(sort -u "$T/sizes")
nsizes=$(printf '%s\n' "$sizes" | grep -c x)
status=0
if [ "$missing" -gt 0 ] || [ "$unreadable" -gt 0 ]; then
  echo "$me: $missing of $nframes frames missing, $unreadable unreadable" >&2
  status=1
fi
if [ "$nsizes" -gt 1 ]; then
  echo "$me: frames differ in resolution: $(printf '%s ' $sizes)" >&2
  status=1
fi
w=$(printf '%s\n' "$sizes" | head -n 1 | cut -dx -f1)
h=$(printf '%s\n' "$sizes" | head -n 1 | cut -dx -f2)

# 2. stats: the last line per frame inside FRAMES, then count / median / min / max / mean
: > "$T/stats"
if [ -n "$glob" ]; then
  # the glob is meant to expand here; split only at newlines so folders with spaces work
  oldifs=$IFS
  IFS='
'
  # shellcheck disable=SC2086
  for s in $glob; do
    [ -f "$s" ] && cat "$s" >> "$T/stats"
  done
  IFS=$oldifs
fi
awk -v a="$fa" -v b="$fb" '
  match($0, /"frame":[0-9]+/) {
    k = substr($0, RSTART + 8, RLENGTH - 8) + 0
    if (k < a || k > b) next
    if (!match($0, /"ms_total":[-0-9.eE+]+/)) next
    ms[k] = substr($0, RSTART + 11, RLENGTH - 11) + 0
  }
  END { for (k in ms) printf "%.6f\n", ms[k] }' "$T/stats" | sort -g > "$T/ms"
summ=$(awk -v frames="$nframes" -v okf="$ok" -v w="${w:-0}" -v h="${h:-0}" '
  { v[NR] = $1; sum += $1 }
  END {
    n = NR
    printf "{\"frames\":%d,\"files_ok\":%d,\"w\":%d,\"h\":%d,\"stats_frames\":%d", frames, okf, w, h, n
    if (n == 0) { printf ",\"ms_total\":null}\n"; exit }
    med = (n % 2) ? v[(n + 1) / 2] : 0.5 * (v[n / 2] + v[n / 2 + 1])
    printf ",\"ms_total\":{\"median\":%.3f,\"min\":%.3f,\"max\":%.3f,\"mean\":%.3f}}\n", med, v[1], v[n], sum / n
  }' "$T/ms")
printf '%s\n' "$summ"
if [ -n "$summary" ]; then
  printf '%s\n' "$summ" > "$summary.tmp.$$" && mv "$summary.tmp.$$" "$summary" ||
    { echo "$me: cannot write $summary" >&2; status=1; }
fi
[ "$quiet" -eq 1 ] || [ "$status" -ne 0 ] ||
  echo "$me: all $nframes frames present and readable (${w}x${h})" >&2
exit "$status"
