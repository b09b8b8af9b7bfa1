#!/usr/bin/env bash
# Installs the Debian 12 packages magcald needs to build, test and run. Works from a root shell
# (no sudo needed, none may be installed) and from a user who has sudo (it asks for it).
set -euo pipefail
if [ "$(id -u)" -ne 0 ]; then
    if ! command -v sudo >/dev/null 2>&1; then
        echo "tools/deps.sh: installing packages needs root: run it as root, or install sudo" >&2
        exit 1
    fi
    exec sudo -- "$0" "$@"
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends \
    cmake g++ make pkg-config git ca-certificates ccache \
    libeigen3-dev libi2c-dev libsystemd-dev libcli11-dev libfmt-dev \
    libgtest-dev libgmock-dev libbenchmark-dev \
    dbus dbus-daemon dbus-bin systemd util-linux procps tmux i2c-tools dpkg-dev file \
    clang-14 libclang-rt-14-dev clang-tidy-14 cppcheck
