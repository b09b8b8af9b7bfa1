#!/usr/bin/env bash
# CI's packaging and Raspberry Pi legs (.ci/run calls it after tools/test.sh): the Release
# amd64 package built, installed, checked and purged (tools/package.sh, tools/check-package.sh),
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
step "Release package, amd64 (tools/package.sh)" "$top/tools/package.sh" amd64
step "install, check, purge (tools/check-package.sh)" "$top/tools/check-package.sh"
step "cross packages (tools/cross-deps.sh aarch64)" "$top/tools/cross-deps.sh" aarch64
step "aarch64 unit tests under qemu (tools/cross-test.sh)" "$top/tools/cross-test.sh" aarch64
echo "== packaging and cross legs done in ${SECONDS} s:"
printf '  %s\n' "${timings[@]}"
