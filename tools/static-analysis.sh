#!/usr/bin/env bash
# Static analysis of src/ (and the project's headers it includes): clang-tidy 14 with the
# checks in .clang-tidy, then cppcheck with the settings below and tools/cppcheck/. Both read
# BUILD_DIR/compile_commands.json (configured here if missing: the include views exist after
# configuring; nothing needs to be built). Fails on any finding.
# Usage: tools/static-analysis.sh [BUILD_DIR (default build)] [FILE.cpp...]
# With files, only those (e.g. the ones a change touched); CI checks all of src/.
# Environment: STATIC_ANALYSIS_NO_ANALYZER=1 leaves out clang-tidy's clang-analyzer-* checks
# (the path-sensitive ones: a third or more of the time). CI sets it to keep its run under 30
# minutes; run without it by hand before a release, and on the files a change touched.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
build=$(realpath -m "${1:-$top/build}")
[ $# -gt 0 ] && shift
jobs=$(nproc 2>/dev/null || echo 2)
for tool in clang-tidy-14 cppcheck; do
    if ! command -v "$tool" >/dev/null; then
        echo "tools/static-analysis.sh: needs $tool (tools/deps.sh --ci installs it)" >&2
        exit 1
    fi
done
if [ ! -f "$build/compile_commands.json" ]; then
    echo "== configuring $build for its compile_commands.json"
    cmake -S "$top" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMAGCALD_BUILD_TESTS=ON -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null
fi
cd "$top"
if [ $# -gt 0 ]; then
    sources=("$@")
else
    # What the build compiles from src/: the files themselves, and for a layer built as a unity
    # (the CLI, src/CMakeLists.txt) the unit that includes them, so its headers are read once.
    mapfile -t sources < <(sed -n 's/^ *"file": "\(.*\)",\{0,1\}$/\1/p' "$build/compile_commands.json" | sort -u |
        grep -E -e "^$top/src/" -e "^$build/src/.*/Unity/")
fi
# Findings in the project's headers, and in the src/ files a unity includes.
header_filter="$(sed -n "s/^HeaderFilterRegex: '\(.*\)'$/\1/p" .clang-tidy)|^$top/src/.*\.cpp\$"
filters=()
# cppcheck names the files as the database does: absolute paths.
# A file built inside a unity (the CLI) is not in the database itself: cppcheck checks the
# unity that includes it.
for f in "${sources[@]}"; do
    f=$(realpath -m "$f")
    filters+=(--file-filter="$f")
    if ! grep -qF "\"file\": \"$f\"" "$build/compile_commands.json"; then
        while IFS= read -r unity; do filters+=(--file-filter="$unity"); done < <(
            grep -rlF "#include \"$f\"" "$build/src" --include='unity_*.cxx' 2>/dev/null || true)
    fi
done
SECONDS=0
status=0

extra_checks=
analyzer="with clang-analyzer"
if [ "${STATIC_ANALYSIS_NO_ANALYZER:-0}" = 1 ]; then
    extra_checks=-clang-analyzer-*
    analyzer="without clang-analyzer (STATIC_ANALYSIS_NO_ANALYZER=1)"
fi
echo "== clang-tidy ($(printf '%s' "${#sources[@]}") files, $jobs at a time, $analyzer)"
logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT
# One process per file, its output kept apart so parallel runs do not interleave; a failed
# file leaves a mark. -Wno-unknown-warning-option: the database is g++'s.
# The config named, not looked up: a unity file lives in the build folder, which may be
# anywhere. A unity includes .cpp files by design, which bugprone-suspicious-include reports.
# A clean run is remembered under its key (tools/tidy-key.py: the tool, its settings, the compile
# command and the preprocessed file with every header it reads), outside the clone, and a file
# whose key was clean is not analysed again: CI's fresh clone of a tree this machine has checked
# before costs a preprocessing a file. Findings are never cached, so they always show.
# MAGCALD_NO_TIDY_CACHE=1 analyses every file.
tidy_cache=
if [ "${MAGCALD_NO_TIDY_CACHE:-0}" != 1 ] && command -v python3 >/dev/null; then
    tidy_cache=${XDG_CACHE_HOME:-$HOME/.cache}/magcald-clang-tidy
    mkdir -p "$tidy_cache" 2>/dev/null || tidy_cache=
fi
printf '%s\n' "${sources[@]}" | xargs -P "$jobs" -I{} sh -c '
    log="$2/$(echo "$1" | tr / _).log"
    checks=$5
    case $1 in */Unity/*) checks="${checks:+$checks,}-bugprone-suspicious-include" ;; esac
    key=
    if [ -n "$6" ]; then
        key=$(python3 "$4/tools/tidy-key.py" "$0" "$4" "$1" "$checks" "$3") || key=
        if [ -n "$key" ] && [ -f "$6/$key" ]; then touch "$log.cached"; exit 0; fi
    fi
    if clang-tidy-14 -p "$0" --config-file="$4/.clang-tidy" --checks="$checks" --quiet --header-filter="$3" \
        --extra-arg=-Wno-unknown-warning-option "$1" >"$log" 2>&1; then
        if [ -n "$key" ]; then touch "$6/$key"; fi  # not "&&": an empty key must not fail the file
    else
        touch "$log.failed"
    fi
' "$build" {} "$logs" "$header_filter" "$top" "$extra_checks" "$tidy_cache"
tidy_failed=$(find "$logs" -name '*.failed' | wc -l)
if [ "$tidy_failed" -gt 0 ]; then
    status=1
    for mark in "$logs"/*.failed; do
        # The findings (and the lines they point at), without clang's "N warnings generated".
        grep -v -e ' warnings\? generated\.$' -e '^Suppressed ' -e '^Use -header-filter' "${mark%.failed}" || true
    done
    echo "!! clang-tidy: findings in $tidy_failed file(s)" >&2
else
    echo "   clean (${SECONDS} s; $(find "$logs" -name '*.cached' | wc -l) of ${#sources[@]} files clean before, from $tidy_cache)"
fi

echo "== cppcheck"
# warning, performance and portability in full; style too, but for the ids in
# tools/cppcheck/suppressions.txt (each with its reason). Inline suppressions need a reason
# in a comment beside them.
if ! cppcheck --project="$build/compile_commands.json" "${filters[@]}" -j "$jobs" --std=c++20 \
        --enable=warning,performance,portability,style --inline-suppr \
        --suppressions-list="$top/tools/cppcheck/suppressions.txt" --error-exitcode=1 --quiet \
        --template='{file}:{line}: {severity} [{id}] {message}'; then
    status=1
    echo "!! cppcheck: findings above" >&2
else
    echo "   clean"
fi
[ "$status" -eq 0 ] && echo "== static analysis clean (${SECONDS} s)"
exit "$status"
