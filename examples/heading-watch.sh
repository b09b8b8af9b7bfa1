#!/usr/bin/env bash
# Prints magcald's heading, then again each time it changes: `magcald watch --json` (one JSON
# object a change, NaN as null) through jq (Debian: apt install jq).
#
# Run it:
#   examples/heading-watch.sh                        # the system bus (the installed daemon)
#   examples/heading-watch.sh session                # the session bus
#   MAGCALD_BUS=unix:path=/run/x examples/heading-watch.sh   # another bus, by its address
#   MAGCALD=build/magcald examples/heading-watch.sh  # a magcald not on PATH (a build tree)
# One line a change, e.g. "heading 123.45 (time 2026-12-24T07:35:24.831Z)". Ctrl-C stops it.
set -euo pipefail
bus=${1:-${MAGCALD_BUS:-system}}
magcald=${MAGCALD:-magcald}
# --unbuffered: each line as it comes, not when jq's buffer fills.
"$magcald" watch --json --bus "$bus" |
    jq --unbuffered -r 'select(has("Heading")) |
        if .Heading == null then "no heading (time \(.time))"
        else "heading \(.Heading * 100 | round / 100) (time \(.time))" end'
