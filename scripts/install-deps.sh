#!/bin/sh
# Install the Debian packages ldir needs, only those missing (make deps).
# Checked with dpkg so that a machine that has everything does no network work.
set -e
PKGS="pkg-config gcc g++ make libosmesa6-dev libopenimageio-dev openimageio-tools libopenexr-dev
      libassimp-dev assimp-testmodels libcmocka-dev libcjson-dev zlib1g-dev colmap clang libclang-rt-14-dev parallel
      slurmctld slurmd slurm-client munge"
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
echo "install-deps: installing$missing" >&2
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q >&2
# shellcheck disable=SC2086
$SUDO apt-get install -y -q --no-install-recommends $missing >&2
