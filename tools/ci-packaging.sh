#!/usr/bin/env bash
# CI's packaging and Raspberry Pi legs (.ci/run calls it after tools/test.sh): the Release
# amd64 package built, linted (lintian), installed, checked and purged (tools/package.sh,
# tools/check-package.sh),
# then the aarch64 cross-build with its unit tests under qemu (tools/cross-deps.sh,
# tools/cross-test.sh). Prints how long each step took.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
SECONDS=0
timings=()
step() {  # NAME COMMAND...
    local name=$1 start=$SECONDS
    shift
    echo "== $name"
    "$@"
    timings+=("$(printf '%-44s %4d s' "$name" $((SECONDS - start)))")
}
# tools/test.sh's normal pass built build/ as the package is built (Release, for /usr):
# packaging that build adds only the configure and cpack, not a second compile.
step "Release package, amd64 (tools/package.sh)" "$top/tools/package.sh" amd64 "$top/build"
# No lintian error or warning; the ones accepted are overridden, each with its reason, in
# packaging/debian/lintian-overrides (installed as /usr/share/lintian/overrides/magcald,
# where lintian reads them). The informational tags are printed, not failed on.
step "lintian, amd64 package" lintian --fail-on error,warning --info --display-info "$(ls "$top"/build/magcald_*.deb)"
step "install, check, purge (tools/check-package.sh)" "$top/tools/check-package.sh" "$(ls "$top"/build/magcald_*.deb)"
# .ci/run installs them beforehand, beside the builds.
if command -v aarch64-linux-gnu-g++ >/dev/null && command -v qemu-aarch64 >/dev/null; then
    echo "== cross packages: the aarch64 compiler and qemu are installed already"
else
    step "cross packages (tools/cross-deps.sh aarch64)" "$top/tools/cross-deps.sh" aarch64
fi
# -O1: the same code paths, about a sixth less compile than -O2 (tools/cross-test.sh's default).
step "aarch64 unit tests under qemu (tools/cross-test.sh)" env MAGCALD_CROSS_CXXFLAGS=-O1 "$top/tools/cross-test.sh" aarch64
echo "== packaging and cross legs done in ${SECONDS} s:"
printf '  %s\n' "${timings[@]}"
