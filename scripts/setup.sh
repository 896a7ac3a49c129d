#!/usr/bin/env bash
# Installs the missing Debian packages, then configures and builds binpick (Release).
# Idempotent: packages already installed are not touched, the build is incremental.
# Environment: BINPICK_BUILD_DIR (default: build), BINPICK_JOBS (default: nproc).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${BINPICK_BUILD_DIR:-$root/build}
jobs=${BINPICK_JOBS:-$(nproc)}
# ccache across clones of the repository (CI builds a fresh one): paths relative to it, the
# working folder not hashed.
export CCACHE_BASEDIR=$root CCACHE_NOHASHDIR=1

missing=()
while read -r pkg; do
  [[ -z "$pkg" || "$pkg" == \#* ]] && continue
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done < "$root/scripts/debian-packages.txt"

if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  sudo=()
  [[ $(id -u) -ne 0 ]] && sudo=(sudo)
  "${sudo[@]}" apt-get update -q
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build "$build_dir" -j "$jobs"
