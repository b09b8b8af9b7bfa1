#!/usr/bin/env bash
# Installs what tools/cross-test.sh needs on Debian 12: the cross compilers, the target
# architectures' -dev packages over Debian multiarch, and qemu-user to run the test binaries.
# Usage: tools/cross-deps.sh [aarch64|armhf]...   (default: both). Root, or a user with sudo.
set -euo pipefail
if [ "$(id -u)" -ne 0 ]; then
    if ! command -v sudo >/dev/null 2>&1; then
        echo "tools/cross-deps.sh: installing packages needs root: run it as root, or install sudo" >&2
        exit 1
    fi
    exec sudo -- "$0" "$@"
fi
[ $# -gt 0 ] || set -- aarch64 armhf
packages=(qemu-user libeigen3-dev libcli11-dev)  # Eigen and CLI11 are header-only: the host's serve
for target in "$@"; do
    case $target in
        aarch64) arch=arm64 triplet=aarch64-linux-gnu ;;
        armhf) arch=armhf triplet=arm-linux-gnueabihf ;;
        *) echo "tools/cross-deps.sh: unknown target '$target' (aarch64 or armhf)" >&2; exit 2 ;;
    esac
    dpkg --add-architecture "$arch"
    packages+=("g++-$triplet" "libi2c-dev:$arch" "libsystemd-dev:$arch" "libfmt-dev:$arch"
               "libgtest-dev:$arch" "libgmock-dev:$arch")
done
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends "${packages[@]}"
