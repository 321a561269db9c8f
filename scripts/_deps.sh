#!/usr/bin/env bash
# Shared by scripts/demo and scripts/test: installs the Debian packages swayless
# needs (when run as root) or names exactly what is missing (otherwise).
# Usage: source scripts/_deps.sh; swayless_ensure_deps [core|all]
set -euo pipefail

SWAYLESS_CORE_PACKAGES=(build-essential cmake libeigen3-dev libcli11-dev nlohmann-json3-dev)
SWAYLESS_ALL_PACKAGES=("${SWAYLESS_CORE_PACKAGES[@]}" catch2 libbenchmark-dev
  pybind11-dev python3-pybind11 python3-numpy python3-pytest python3-matplotlib
  python3-setuptools python3-venv python3-pip python3-dev libopencv-contrib-dev)

swayless_ensure_deps() {
  local which=${1:-all} missing=() p
  local -a want
  if [ "$which" = core ]; then want=("${SWAYLESS_CORE_PACKAGES[@]}"); else want=("${SWAYLESS_ALL_PACKAGES[@]}"); fi
  for p in "${want[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null; then
    echo "swayless: installing missing Debian packages: ${missing[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    echo "swayless: missing Debian packages; install them with:" >&2
    echo "  sudo apt-get install ${missing[*]}" >&2
    exit 1
  fi
}

# An interpreter that has numpy (the first python3 on PATH may not).
swayless_python() {
  local c
  for c in /usr/bin/python3 python3; do
    if command -v "$c" >/dev/null && "$c" -c 'import numpy' 2>/dev/null; then command -v "$c"; return 0; fi
  done
  echo /usr/bin/python3
}
