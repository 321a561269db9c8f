#!/usr/bin/env bash
# Shared by scripts/demo, scripts/test and scripts/fuzz: installs the Debian packages swayless
# needs (when run as root) or names exactly what is missing (otherwise).
# Usage: source scripts/_deps.sh; swayless_ensure_deps [core|demo|fuzz|all]
set -euo pipefail

SWAYLESS_CORE_PACKAGES=(build-essential cmake libeigen3-dev libcli11-dev nlohmann-json3-dev)
# clang + its runtime libraries (libFuzzer, ASan, UBSan) for scripts/fuzz
SWAYLESS_FUZZ_PACKAGES=("${SWAYLESS_CORE_PACKAGES[@]}" catch2 clang libclang-rt-14-dev)
# avr-gcc + avr-libc build the stepper firmware (examples/stepper/firmware), simavr runs it
SWAYLESS_FIRMWARE_PACKAGES=(gcc-avr avr-libc simavr libsimavr-dev)
# scripts/demo: the whole chain (OpenCV's aruco renders and tracks the frames) and its figures
SWAYLESS_DEMO_PACKAGES=("${SWAYLESS_CORE_PACKAGES[@]}" libopencv-contrib-dev python3-numpy python3-matplotlib)
# the Cortex-M4F cross compiler with newlib and its libstdc++ build the core for a controller
# (examples/mcu), QEMU runs it (the mps2-an386 machine)
SWAYLESS_MCU_PACKAGES=(gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm)
SWAYLESS_ALL_PACKAGES=("${SWAYLESS_CORE_PACKAGES[@]}" "${SWAYLESS_FIRMWARE_PACKAGES[@]}" "${SWAYLESS_MCU_PACKAGES[@]}"
  catch2 libbenchmark-dev
  pybind11-dev python3-pybind11 python3-numpy python3-pytest python3-matplotlib
  python3-nbclient python3-ipykernel python3-nbformat
  python3-setuptools python3-venv python3-pip python3-dev libopencv-contrib-dev
  valgrind clang libclang-rt-14-dev)

swayless_ensure_deps() {
  local which=${1:-all} missing=() p
  local -a want
  case "$which" in
    core) want=("${SWAYLESS_CORE_PACKAGES[@]}") ;;
    fuzz) want=("${SWAYLESS_FUZZ_PACKAGES[@]}") ;;
    demo) want=("${SWAYLESS_DEMO_PACKAGES[@]}") ;;
    *) want=("${SWAYLESS_ALL_PACKAGES[@]}") ;;
  esac
  for p in "${want[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null; then
    echo "swayless: installing missing Debian packages: ${missing[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    # wait for another installer holding the dpkg lock instead of failing
    apt-get install -y -qq --no-install-recommends -o DPkg::Lock::Timeout=600 "${missing[@]}" >/dev/null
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
