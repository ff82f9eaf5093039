#!/bin/sh
# corpus.sh: the scene corpus (scenes/corpus/, paths/corpus/; docs/corpus.md) in every mode.
#
#   sh scripts/corpus.sh LDIR OUTDIR [SCENE ...]      (make corpus: every scene into out/corpus)
#
# Per scene: capture, prep, the truth of each of its paths, every mode rendered along them with
# --stats, `ldir eval --json` against the truth. OUTDIR/report.md has one table (scene x mode,
# pooled over the scene's paths: holes, PSNR over the truth's covered pixels and over the whole
# frame, SSIM, wrong surface, extra coverage, mean and median ms a frame, the data the mode reads)
# and the issue-16 targets per scene; OUTDIR/SCENE/sheet.png is a contact sheet (the middle frame
# of each path: truth, then every mode). CORPUS_FRAMES=A-B renders only those frames of each path.
# Exit 1 if a command fails (the targets are reported, not enforced).
set -u
[ $# -ge 2 ] || { echo "usage: corpus.sh LDIR OUTDIR [SCENE ...]" >&2; exit 2; }
LDIR=$1
OUT=$2
shift 2
ROOT=$(cd "$(dirname "$0")/.." && pwd)
MODES="adaptive sparse splat dense mesh"
SCENES=${*:-$(ls "$ROOT/scenes/corpus" | sed -n 's/\.scene$//p')}
FR=${CORPUS_FRAMES:+--frames $CORPUS_FRAMES}
fail() { echo "corpus.sh: $*" >&2; exit 1; }
mkdir -p "$OUT" || exit 1
# the paths of a scene: the concentric-circle scenes walk the rings, the others leave the circle,
# orbit above it and zoom
paths_of() {
  case $1 in
    *circles*) echo "rings walk_out" ;;
    *) echo "walk_out orbit_high zoom" ;;
  esac
}
for s in $SCENES; do
  S="$ROOT/scenes/corpus/$s.scene"
  [ -f "$S" ] || fail "no scene $S"
  d="$OUT/$s"
  mkdir -p "$d" || exit 1
  "$LDIR" --quiet capture "$S" -o "$d/ds" --force || fail "$s: capture"
  "$LDIR" --quiet prep "$d/ds" || fail "$s: prep"
  sheet=""
  for p in $(paths_of "$s"); do
    P="$ROOT/paths/corpus/$p.path"
    "$LDIR" --quiet truth "$S" "$P" $FR -o "$d/$p/truth.####.exr" || fail "$s $p: truth"
    for m in $MODES; do
      "$LDIR" --quiet render "$d/ds" "$P" --mode $m $FR -o "$d/$p/$m.####.exr" \
        --stats "$d/$p/$m.jsonl" || fail "$s $p $m: render"
      "$LDIR" --quiet eval "$d/$p/$m.####.exr" "$d/$p/truth.####.exr" $FR --dataset "$d/ds" \
        --json "$d/$p/$m.json" >/dev/null || fail "$s $p $m: eval"
    done
    mid=$(ls "$d/$p" | sed -n 's/^truth\.\([0-9]*\)\.exr$/\1/p' | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
    row=""
    for m in truth $MODES; do row="$row $d/$p/$m.$mid.exr"; done
    sheet="$sheet $row"
  done
  n=$(echo "$(paths_of "$s")" | wc -w)
  # shellcheck disable=SC2086
  oiiotool $sheet --mosaic 6x$n --ch R,G,B --colorconvert linear sRGB -d uint8 -o "$d/sheet.png" 2>/dev/null ||
    fail "$s: contact sheet"
done
python3 - "$OUT" "$MODES" $SCENES <<'EOF' || fail "report"
import json, os, statistics, sys
out, modes, scenes = sys.argv[1], sys.argv[2].split(), sys.argv[3:]
def paths_of(s):
    return ["rings", "walk_out"] if "circles" in s else ["walk_out", "orbit_high", "zoom"]
def du(p):
    if os.path.isfile(p): return os.path.getsize(p)
    return sum(os.path.getsize(os.path.join(a, f)) for a, _, fs in os.walk(p) for f in fs)
def sparse_bytes(ds):
    n = 0
    for line in open(os.path.join(ds, "views.txt")):
        t = line.split()
        if len(t) > 3 and t[0] == "view" and t[2] == "sparse": n += os.path.getsize(os.path.join(ds, t[-1]))
    return n
rows, verdicts = [], []
for s in scenes:
    ds = os.path.join(out, s, "ds")
    size = {"dense": du(os.path.join(ds, "dense")), "sparse": sparse_bytes(ds),
            "adaptive": du(os.path.join(ds, "adaptive", "patches.bin"))}
    size["splat"] = size["mesh"] = size["sparse"]
    agg = {}
    for m in modes:
        fr, ms = [], []
        for p in paths_of(s):
            fr += json.load(open(os.path.join(out, s, p, m + ".json")))["frames"]
            ms += [json.loads(l)["ms_total"] for l in open(os.path.join(out, s, p, m + ".jsonl"))]
        cov = [f["psnr_covered"] for f in fr if f["psnr_covered"] is not None]
        frm = [f["psnr_frame"] for f in fr if f["psnr_frame"] is not None]
        mean = lambda k: sum(f[k] for f in fr) / len(fr)
        agg[m] = dict(holes=mean("holes"), cov=sum(cov) / len(cov) if cov else float("inf"),
                      frm=sum(frm) / len(frm) if frm else float("inf"), ssim=mean("ssim"),
                      wrong=mean("wrong_surface"), extra=mean("extra"), ms=sum(ms) / len(ms),
                      med=statistics.median(ms), mb=size[m] / 1e6, n=len(fr))
        a = agg[m]
        rows.append("| %s | %s | %.3f %% | %.2f | %.2f | %.4f | %.3f %% | %.3f %% | %.2f | %.2f | %.2f |" % (
            s, m, 100 * a["holes"], a["cov"], a["frm"], a["ssim"], 100 * a["wrong"], 100 * a["extra"],
            a["ms"], a["med"], a["mb"]))
    A, D, S = agg["adaptive"], agg["dense"], agg["sparse"]
    t = [("holes <= dense's", A["holes"] <= D["holes"]), ("holes <= sparse's / 4", A["holes"] <= S["holes"] / 4),
         ("PSNR >= dense - 0.5 dB", A["cov"] >= D["cov"] - 0.5),
         ("wrong surface <= max(1 %, 1.2x dense)", A["wrong"] <= max(0.01, 1.2 * D["wrong"]))]
    verdicts.append("| %s | %s |" % (s, " | ".join("met" if ok else "**not met**" for _, ok in t)))
names = ["holes <= dense's", "holes <= sparse's / 4", "PSNR >= dense - 0.5 dB", "wrong surface <= max(1 %, 1.2x dense)"]
with open(os.path.join(out, "report.md"), "w") as f:
    f.write("# Corpus report\n\nscripts/corpus.sh (docs/corpus.md): every scene of scenes/corpus/ on its paths, "
            "pooled over their frames (PSNR: means over frames, identical frames left out).\n\n")
    f.write("| scene | mode | holes | PSNR covered (dB) | PSNR frame (dB) | SSIM | wrong surface | extra | mean ms | median ms | data MB |\n")
    f.write("|---|---|---|---|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n\n")
    f.write("## Adaptive against the targets (issue 16)\n\n| scene | " + " | ".join(names) + " |\n" + "|---" * 5 + "|\n")
    f.write("\n".join(verdicts) + "\n\nContact sheets: SCENE/sheet.png (per path, the middle frame: truth, " +
            ", ".join(modes) + ").\n")
print("corpus.sh: %s" % os.path.join(out, "report.md"))
EOF
