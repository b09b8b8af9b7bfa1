#!/usr/bin/env bash
# Installs the Debian 12 packages magcald needs to build, test and run (needs root).
set -euo pipefail
if [ "$(id -u)" -ne 0 ]; then
    echo "tools/deps.sh: run as root (sudo tools/deps.sh)" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends \
    cmake g++ make pkg-config git ca-certificates \
    libeigen3-dev libi2c-dev libsystemd-dev libcli11-dev libinih-dev libfmt-dev \
    libgtest-dev libgmock-dev libbenchmark-dev \
    dbus dbus-daemon dbus-bin systemd util-linux procps tmux i2c-tools
