#!/bin/sh
# Fails unless `systemd-analyze security --offline=true` rates systemd/magcald.service at
# MAX (default 1.0) or lower. For CI: tools/check-unit-security.sh [UNIT] [MAX]
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
unit=${1:-$here/systemd/magcald.service}
max=${2:-1.0}
command -v systemd-analyze >/dev/null || { echo "check-unit-security: systemd-analyze not found" >&2; exit 2; }
report=$(systemd-analyze security --offline=true --no-pager "$unit" 2>&1) || true
level=$(printf '%s\n' "$report" | sed -n 's/.*Overall exposure level for [^:]*: \([0-9.]*\).*/\1/p')
if [ -z "$level" ]; then
    printf '%s\n' "$report" >&2
    echo "check-unit-security: no exposure level in the output above" >&2
    exit 2
fi
printf '%s\n' "$report" | grep '✗' || true
if awk -v l="$level" -v m="$max" 'BEGIN { exit !(l <= m) }'; then
    echo "check-unit-security: $(basename "$unit") exposure $level <= $max: OK"
else
    echo "check-unit-security: $(basename "$unit") exposure $level is above $max" >&2
    exit 1
fi
