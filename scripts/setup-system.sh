#!/usr/bin/env bash
# Install the Debian/Ubuntu packages seamctl needs, if any is missing; the
# one list of them. Usage: setup-system.sh [GROUP...] (default: every group)
#   base    compilers, cmocka, ODE, valgrind, Python, can-utils (make setup, make test)
#   target  the Cortex-M4F cross toolchain and QEMU (make target, make target-test)
#   peers   g++, Eigen and Orocos KDL of the peers benchmark (make bench-peers)
# Runs apt-get as root (directly, or through sudo when available). Exits 0
# when everything is present (installing nothing), 1 when a package is
# missing and cannot be installed (`make bench` then records the peers as
# not run instead of failing).
set -euo pipefail
declare -A group=(
    [base]="gcc make pkg-config clang libcmocka-dev libode-dev valgrind python3 python3-venv python3-pip can-utils"
    [target]="gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm"
    [peers]="g++ libeigen3-dev liborocos-kdl-dev"
)
# the commands each group must provide: removing qemu-system-common (e.g.
# together with qemu-system-x86) takes qemu-system-arm's binary with it
declare -A commands=([base]="" [target]="arm-none-eabi-gcc qemu-system-arm" [peers]="g++")
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(base target peers)
pkgs=()
for g in "${names[@]}"; do
    [ -n "${group[$g]+x}" ] || { echo "setup-system: unknown group '$g' (base, target, peers)" >&2; exit 2; }
    read -ra list <<<"${group[$g]}"
    pkgs+=("${list[@]}")
    if [ "$g" = base ]; then
        # Where the distribution splits clang's sanitizer/fuzzer runtime into
        # its own package (Debian 12: libclang-rt-dev), the fuzz smoke test needs it too.
        rt_policy=$(apt-cache policy libclang-rt-dev 2>/dev/null || true)
        if [[ $rt_policy == *"Candidate: "[0-9]* ]]; then
            pkgs+=(libclang-rt-dev)
        fi
    fi
done
missing=()
for p in "${pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# python3 -m venv may also be provided by a non-Debian Python (pyenv); accept it.
if [ ${#missing[@]} -gt 0 ] && printf '%s\n' "${missing[@]}" | grep -qx python3-venv; then
    if python3 -c 'import venv, ensurepip' 2>/dev/null; then
        missing=("${missing[@]/python3-venv}")
    fi
fi
# a group whose packages are installed but whose commands are gone: reinstall it
for g in "${names[@]}"; do
    for c in ${commands[$g]}; do
        if ! command -v "$c" >/dev/null; then
            read -ra list <<<"${group[$g]}"
            missing+=("${list[@]}")
            break
        fi
    done
done
missing=($(printf '%s\n' "${missing[@]}" | grep -v '^$' | sort -u || true))
if [ ${#missing[@]} -eq 0 ]; then
    echo "setup-system: all packages present (${names[*]})"
    exit 0
fi
echo "setup-system: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "setup-system: need root or sudo to install ${missing[*]}" >&2; exit 1; }
    SUDO=sudo
fi
export DEBIAN_FRONTEND=noninteractive
# a fresh machine has no package lists yet: update once, then install
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
