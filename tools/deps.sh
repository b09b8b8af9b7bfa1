#!/usr/bin/env bash
# Installs the Debian 12 packages magcald needs to build, test and run. Works from a root shell
# (no sudo needed, none may be installed) and from a user who has sudo (it asks for it).
# Usage: tools/deps.sh [--ci]
#   --ci  also CI's own tools (.ci/run): clang 14 with libFuzzer (tools/fuzz.sh), clang-tidy and
#         cppcheck (tools/static-analysis.sh), dpkg-dev and file (tools/package.sh), lintian
#         (tools/ci-packaging.sh). About
#         600 MB installed that tools/test.sh does not use, so the test command leaves them out.
set -euo pipefail
ci=0
case ${1:-} in
    '') ;;
    --ci) ci=1 ;;
    *) echo "usage: tools/deps.sh [--ci]" >&2; exit 2 ;;
esac
if [ "$(id -u)" -ne 0 ]; then
    if ! command -v sudo >/dev/null 2>&1; then
        echo "tools/deps.sh: installing packages needs root: run it as root, or install sudo" >&2
        exit 1
    fi
    exec sudo -- "$0" "$@"
fi
export DEBIAN_FRONTEND=noninteractive
packages=(
    cmake ninja-build g++ make pkg-config git ca-certificates ccache
    libeigen3-dev libi2c-dev libsystemd-dev libcli11-dev libfmt-dev
    libgtest-dev libgmock-dev libbenchmark-dev
    dbus dbus-daemon dbus-bin systemd util-linux procps tmux i2c-tools
    # the man pages (docs/man) and the completion's test
    scdoc gzip bash-completion
    # tests/integration/test_dbus_sensorproxy.cpp: the real monitor-sensor, run as user geoclue
    iio-sensor-proxy geoclue-2.0
    # magcald watch --json parsed in the tests, and the examples (examples/): Python with Gio, jq
    python3 python3-gi jq
)
# The NMEA output's consumer in the tests (tests/integration/test_dbus_nmea.cpp): Debian's own
# gpsd, started on a port of the test's, and gpspipe. (On a machine with systemd the package
# also enables its gpsd.socket on localhost:2947; the tests never use it.)
packages+=(gpsd gpsd-clients)
[ "$ci" = 1 ] && packages+=(dpkg-dev file lintian clang-14 libclang-rt-14-dev clang-tidy-14 cppcheck)
apt-get update
apt-get install -y --no-install-recommends "${packages[@]}"
