#!/bin/sh
# slurm.sh: scripts/ldir-slurm.sh on a real single-node Slurm cluster started here (munged,
# slurmctld, slurmd as root, private state dir, cluster name and free ports, torn down on exit;
# two copies of the test run side by side without meeting): a 4-task job array
# renders a 10-frame orbit, the dependent gather job checks every frame, and the frames equal a
# single-process render pixel for pixel. Needs root and the Debian packages slurmctld slurmd
# slurm-client munge (scripts/install-deps.sh). Setup takes about 5 s, the jobs about 10 s
# (the scheduler's cycle). Env: LDIR (optimised binary), ROOT (the tree).
set -u
: "${LDIR:?LDIR must name the ldir binary}"
fail() { echo "slurm.sh: $*" >&2; exit 1; }
for b in munged slurmctld slurmd sbatch sinfo; do
  command -v "$b" > /dev/null 2>&1 || PATH="$PATH:/usr/sbin:/sbin"
  command -v "$b" > /dev/null 2>&1 ||
    fail "$b not found: install slurmctld slurmd slurm-client munge (make deps)"
done
[ "$(id -u)" -eq 0 ] || fail "needs root (slurmd runs jobs as their user); run make test as root"
[ -r /etc/munge/munge.key ] || fail "/etc/munge/munge.key missing (reinstall package munge)"
T=$(mktemp -d "${TMPDIR:-/tmp}/ldir_cli_slurm.XXXXXX") || exit 1
chmod 755 "$T"
S="$T/slurm"
stop() {
  for f in "$S/slurmd.pid" "$S/slurmctld.pid" "$S/munge/munged.pid"; do
    [ -s "$f" ] && kill "$(cat "$f")" 2> /dev/null
  done
  # wait (at most 5 s) for the daemons to go before removing their files
  i=0
  while [ $i -lt 50 ]; do
    alive=0
    for f in "$S/slurmd.pid" "$S/slurmctld.pid" "$S/munge/munged.pid"; do
      [ -s "$f" ] && kill -0 "$(cat "$f")" 2> /dev/null && alive=1
    done
    [ $alive -eq 0 ] && break
    sleep 0.1
    i=$((i + 1))
  done
  rm -rf "$T"
}
trap stop EXIT
trap 'exit 1' INT TERM
mkdir -p "$S/state" "$S/spool" "$S/log" "$S/munge" || exit 1
chmod 700 "$S/munge"
cp /etc/munge/munge.key "$S/munge/munge.key" && chmod 600 "$S/munge/munge.key" || exit 1
munged --force -S "$S/munge/sock" --key-file="$S/munge/munge.key" --pid-file="$S/munge/munged.pid" \
  --log-file="$S/munge/munged.log" --seed-file="$S/munge/seed" || fail "munged did not start"

# Two ports the kernel says are free (bound to port 0, then released), so that two test runs on
# one machine, or anything else listening, do not meet. Between the probe and slurmctld's bind
# another process could take one: then the start is tried again with fresh ports (3 times).
free_ports() {
  python3 -c 'import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("", 0))
print(*[x.getsockname()[1] for x in s])'
}
host=$(hostname -s)
write_conf() { # CTLD_PORT SLURMD_PORT
cat > "$S/slurm.conf" << EOF
ClusterName=ldirtest$$
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$S/munge/sock
CredType=cred/munge
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/log/slurmctld.log
SlurmdLogFile=$S/log/slurmd.log
SlurmctldPort=$1
SlurmdPort=$2
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
# schedule every second (default 60): a dependent job then starts within about 1 s
SchedulerParameters=sched_interval=1
ReturnToService=2
MpiDefault=none
InactiveLimit=0
MinJobAge=30
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=ldirtest Nodes=ALL Default=YES MaxTime=10 State=UP
EOF
}
export SLURM_CONF="$S/slurm.conf"
# the daemons of a failed attempt: stopped, their pid files removed, before the next one
stop_daemons() {
  for f in "$S/slurmd.pid" "$S/slurmctld.pid"; do
    [ -s "$f" ] && kill "$(cat "$f")" 2> /dev/null
  done
  sleep 1
  rm -f "$S/slurmd.pid" "$S/slurmctld.pid"
}
up=0
for attempt in 1 2 3; do
  ports=$(free_ports) || fail "python3 could not find free ports"
  write_conf $ports
  if slurmctld -c -i && slurmd; then
    i=0
    until sinfo -h -o %t 2> /dev/null | grep -q idle; do
      i=$((i + 1))
      [ $i -lt 300 ] || break
      sleep 0.1
    done
    [ $i -lt 300 ] && { up=1; break; }
  fi
  echo "slurm.sh: attempt $attempt on ports $ports failed: $(tail -n 2 "$S/log/slurmctld.log" "$S/log/slurmd.log" 2> /dev/null)" >&2
  stop_daemons
done
[ $up -eq 1 ] || fail "the one-node cluster did not come up in 3 attempts"

# data: a 64x48 mannequin capture and a 10-frame orbit (LDI runs cross the 4 chunks' boundaries)
sed 's/^rig circle \(.*\) res [0-9]* [0-9]* /rig circle \1 res 64 48 /' "$ROOT/scenes/mannequin_rods.scene" > "$T/m.scene"
grep -q 'res 64 48' "$T/m.scene" || fail "could not shrink the scene's rig resolution"
"$LDIR" --quiet capture "$T/m.scene" -o "$T/ds" || fail "capture failed"
printf 'res 48 36\nfov 30\norbit radius 3.6 height 0.6 from 30 step 3 frames 10\n' > "$T/p.path"
"$LDIR" --quiet render "$T/ds" "$T/p.path" --mode sparse -o "$T/whole/f.####.exr" || fail "single-process render failed"

ids=$(sh "$ROOT/scripts/ldir-slurm.sh" "$T/ds" "$T/p.path" -o "$T/out/f.####.exr" -n 4 --ldir "$LDIR" \
  --wait --sbatch "-t 5" -- --mode sparse 2> "$T/sub.err") ||
  fail "ldir-slurm.sh --wait failed: $(cat "$T/sub.err"; cat "$T"/out/logs/*.log 2> /dev/null)"
set -- $ids
[ $# -eq 2 ] || fail "ldir-slurm.sh printed '$ids', want two job ids"
[ "$(ls "$T/out/logs" | grep -c "^render-$1_[0-3]\.log$")" -eq 4 ] || fail "not 4 array tasks: $(ls "$T/out/logs")"
grep -q '"frames":10,"files_ok":10,"w":48,"h":36,"stats_frames":10,' "$T/out/stats/summary.json" ||
  fail "gather summary: $(cat "$T/out/stats/summary.json" 2> /dev/null)"
# identical to the single-process render (oiiotool --diff --fail 0 over the 10 frames, one process)
oiiotool --frames 0-9 "$T/whole/f.#.exr" "$T/out/f.#.exr" --fail 0 --diff > "$T/diff.txt" 2>&1 &&
  [ "$(grep -c '^PASS' "$T/diff.txt")" -eq 10 ] || fail "frames differ: $(grep -v PASS "$T/diff.txt")"

# --frames: only those frames; and a failing chunk (a bad render option) cancels the gather job,
# so --wait reports the failure instead of hanging or passing
sh "$ROOT/scripts/ldir-slurm.sh" "$T/ds" "$T/p.path" -o "$T/sub/f.####.exr" -n 2 --frames 2-4 --ldir "$LDIR" \
  --wait -- --mode sparse > /dev/null 2>&1 || fail "--frames 2-4 failed"
[ "$(ls "$T/sub" | grep -c '\.exr$')" -eq 3 ] && [ -f "$T/sub/f.0002.exr" ] && [ -f "$T/sub/f.0004.exr" ] ||
  fail "--frames 2-4 wrote the wrong files"
sh "$ROOT/scripts/ldir-slurm.sh" "$T/ds" "$T/p.path" -o "$T/bad/f.####.exr" -n 2 --ldir "$LDIR" --wait \
  -- --mode sparse --window 0 > /dev/null 2>&1 && fail "a failing render array was reported as success"
exit 0
