#!/usr/bin/env bash
# Mutation testing of our own (Debian packages none for C++). Each mutation in
# tools/mutants/mutations.txt (the curated regression set) or in a generated list
# (tools/mutants/generate.py, --rules FILE) is one exact text replacement in one source file;
# this script applies it in a scratch copy of the tree, rebuilds what the change touches, runs
# the WHOLE suites of the layer the file belongs to (unit for core, chip, sim, io, i2c and sys;
# unit then dbus for service; unit then cli for cli; --named runs only the tests the rule
# names, the quick check of the rule itself), and says whether they noticed:
#   KILLED      a test failed (named), as it should;
#   SURVIVED    every test passed with the code broken: a hole in the suite;
#   EQUIVALENT  it survived, and tools/mutants/equivalent.txt says why no test can tell it from
#               the code (same file, find and replace);
#   INVALID     the mutant does not build (not counted as killed); one that compiles but
#               makes the build's own run of the binary fail (magcald introspect) is KILLED;
#   STALE       (a generated list only) its find text is gone from the tree: not run, not counted.
# The last lines are "killed K, survived S, equivalent E, invalid I" and "mutation score: K of N
# killed" (N counts every mutation run, invalid and equivalent ones included, so a broken rule
# can never raise the score), then the share of the valid, non-equivalent ones killed. Exit 0
# only when every mutation was killed or is equivalent.
#
# Usage: tools/mutants/run.sh [--rules FILE] [--named] [--list] [NAME...]   (no NAME: all of them)
# Environment: MUTANTS_DIR   scratch directory (default <top>/build-mutants): tree/ is a copy
#                            of the sources, build/ a build reused between runs, so only the
#                            mutated object recompiles
#              MUTANTS_SEED_BUILD  a built build directory (with tests) to start build/ from
#                            instead of building everything (default <top>/build when it has
#                            the tests; "none" to build from nothing). Its CMake files name the
#                            tree it was configured from, so the scratch copy is run in a mount
#                            namespace (unshare -m, needs root) where the copies are seen at
#                            those paths: no path changes, no full rebuild.
#              MUTANTS_JOBS  parallel compile jobs (default: the number of cores)
#              MUTANTS_TEST_TIMEOUT  seconds per test binary run or shard (default 300: a mutant
#                            that loops forever is killed by it)
set -euo pipefail
{  # parsed whole before it runs: editing this file during a run cannot derail the run
top=$(cd "$(dirname "$0")/../.." && pwd)
rules=$top/tools/mutants/mutations.txt
equivalents=$top/tools/mutants/equivalent.txt
named_only=
while [ $# -gt 0 ]; do
    case $1 in
        --rules) [ $# -ge 2 ] || { echo "tools/mutants/run.sh: --rules needs a file" >&2; exit 2; }
                 rules=$(cd "$(dirname "$2")" && pwd)/$(basename "$2"); shift 2 ;;
        --named) named_only=1; shift ;;
        *) break ;;
    esac
done
scratch=${MUTANTS_DIR:-$top/build-mutants}
jobs=${MUTANTS_JOBS:-$(nproc 2>/dev/null || echo 2)}
test_timeout=${MUTANTS_TEST_TIMEOUT:-300}

die() { echo "tools/mutants/run.sh: $*" >&2; exit 2; }

# --- the rules ------------------------------------------------------------------------------
# A rule is a block of "key: value" lines starting with "name:"; the value is everything after
# the first ": ". Keys: name, file, find, replace, tests, why. "#" lines are comments.
names=() files=() finds=() replaces=() tests=() whys=()
load_rules() {
    local line key value n=-1 lineno=0
    while IFS= read -r line || [ -n "$line" ]; do
        lineno=$((lineno + 1))
        [[ -z "${line//[[:space:]]/}" || "$line" == \#* ]] && continue
        [[ "$line" == *": "* ]] || die "$rules:$lineno: expected 'key: value', got: $line"
        key=${line%%: *} value=${line#*: }
        case $key in
            name) n=$((n + 1)); names[n]=$value files[n]= finds[n]= replaces[n]= tests[n]= whys[n]= ;;
            file|find|replace|tests|why)
                [ "$n" -ge 0 ] || die "$rules:$lineno: '$key' before the first 'name:'"
                case $key in
                    file) files[n]=$value ;; find) finds[n]=$value ;; replace) replaces[n]=$value ;;
                    tests) tests[n]=$value ;; why) whys[n]=$value ;;
                esac ;;
            *) die "$rules:$lineno: unknown key '$key' (name, file, find, replace, tests, why)" ;;
        esac
    done < "$rules"
    local i j
    for i in "${!names[@]}"; do
        for key in file find tests why; do
            case $key in
                file) value=${files[i]} ;; find) value=${finds[i]} ;; tests) value=${tests[i]} ;; why) value=${whys[i]} ;;
            esac
            [ -n "$value" ] || die "$rules: mutation '${names[i]}' has no '$key:'"
        done
        [ "${finds[i]}" != "${replaces[i]}" ] || die "$rules: mutation '${names[i]}' replaces its text by itself"
        for j in "${!names[@]}"; do
            [ "$j" -lt "$i" ] && [ "${names[j]}" = "${names[i]}" ] && die "$rules: mutation '${names[i]}' is named twice"
        done
    done
    return 0
}

# The suites that judge a mutation of a file: the whole unit suite, and the integration
# suite of the layer above that the file is reached through (run after the unit suite, and
# only if it passed: most mutants die in the unit suite's seconds).
layer_specs() {  # file
    case $1 in
        src/service/*|include/magcald/service/*) echo "unit:* dbus:*" ;;
        src/cli/*|include/magcald/cli/*) echo "unit:* cli:*" ;;
        *) echo "unit:*" ;;
    esac
}
specs_of() {  # rule index
    if [ -n "$named_only" ]; then echo "${tests[$1]}"; else layer_specs "${files[$1]}"; fi
}

# Whether the rule is in equivalent.txt (same file, find and replace): the reason, or nothing.
equivalent_reason() {  # rule index
    [ -f "$equivalents" ] || return 0
    # Through the environment, not awk -v, which would read backslashes in the code as escapes.
    MUT_FILE=${files[$1]} MUT_FIND=${finds[$1]} MUT_REPLACE=${replaces[$1]} awk '
        /^file: /    { file = substr($0, 7) }
        /^find: /    { fi = substr($0, 7) }
        /^replace: / { re = substr($0, 10) }
        /^why: /     { if (file == ENVIRON["MUT_FILE"] && fi == ENVIRON["MUT_FIND"] && re == ENVIRON["MUT_REPLACE"]) {
                           print substr($0, 6); exit } }
    ' "$equivalents"
}

# A test spec is KIND:GTEST_FILTER; the kind names the binary (and its CMake target).
target_of() {
    case $1 in
        unit) echo magcald_unit_tests ;; cli) echo magcald_cli_tests ;; dbus) echo magcald_dbus_tests ;;
        *) die "unknown test kind '$1' (unit, cli, dbus)" ;;
    esac
}
binary_of() {
    case $1 in
        unit) echo "$build/tests/magcald_unit_tests" ;;
        cli) echo "$build/tests/integration/magcald_cli_tests" ;;
        dbus) echo "$build/tests/integration/magcald_dbus_tests" ;;
    esac
}

# How often $2 occurs in the file $1 (exact text, no patterns).
occurrences() {
    local content rest count=0
    IFS= read -r -d '' content < "$1" || true
    rest=$content
    while [[ "$rest" == *"$2"* ]]; do
        rest=${rest#*"$2"}
        count=$((count + 1))
    done
    echo "$count"
}

# Writes $1 with its one occurrence of $2 replaced by $3. The scratch build may carry the
# seed build's -Werror: a mutant that only warns (a parameter it leaves unused) is still a
# mutant to judge, so the file first turns -Wall and -Wextra back into warnings.
apply_mutation() {
    local content
    IFS= read -r -d '' content < "$1" || true
    printf '#pragma GCC diagnostic warning "-Wall"\n#pragma GCC diagnostic warning "-Wextra"\n%s' \
        "${content/"$2"/"$3"}" > "$1.mutant"
    mv "$1.mutant" "$1"
    touch "$1"
}

# --- the scratch tree -------------------------------------------------------------------------
source_files() {
    if git -C "$top" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
        git -C "$top" ls-files --cached --others --exclude-standard -z | tr '\0' '\n' |
            while IFS= read -r f; do [ -f "$top/$f" ] && printf '%s\n' "$f"; done
    else
        (cd "$top" && find . -path './build*' -prune -o -type f -print | sed 's|^\./||')
    fi
}

# Copies what changed since the last run, stamped with the present time (a copy keeping an
# older time than the object built from the previous copy would not be rebuilt), and removes
# what is gone (the CMake globs would still see it).
sync_tree() {
    mkdir -p "$scratch/tree"
    local list=$scratch/files.txt f
    source_files | sort > "$list"
    while IFS= read -r f; do
        if ! cmp -s "$top/$f" "$scratch/tree/$f"; then
            mkdir -p "$(dirname "$scratch/tree/$f")"
            cp "$top/$f" "$scratch/tree/$f"
            touch "$scratch/tree/$f"
        fi
    done < "$list"
    (cd "$scratch/tree" && find . -type f -print | sed 's|^\./||' | sort) |
        comm -23 - "$list" | while IFS= read -r f; do rm -f "$scratch/tree/$f"; done
}

# Starts build/ as a copy of a built directory. Files the same as in the tree that build was
# made from take that tree's modification times (their objects are up to date); every other
# file gets the present time (its objects are rebuilt).
seed_build() {  # seed-build-dir
    local seed=$1 seed_src f
    seed=$(cd "$seed" && pwd)
    seed_src=$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$seed/CMakeCache.txt")
    [ -d "$seed_src" ] || die "$seed was configured from $seed_src, which is gone"
    grep -q '^MAGCALD_BUILD_TESTS:BOOL=ON' "$seed/CMakeCache.txt" || die "$seed is not configured with the tests"
    echo "== starting the scratch build from $seed (configured from $seed_src)"
    cp -a "$seed" "$scratch/build.new"
    while IFS= read -r f; do
        if cmp -s "$scratch/tree/$f" "$seed_src/$f"; then touch -r "$seed_src/$f" "$scratch/tree/$f"
        else touch "$scratch/tree/$f"; fi
    done < "$scratch/files.txt"
    printf '%s\n%s\n' "$seed_src" "$seed" > "$scratch/view"
    mv "$scratch/build.new" "$scratch/build"
}

configure_and_build() {  # targets...
    if [ ! -f "$build/CMakeCache.txt" ]; then
        # No -g (the tests need no debugger) and no -Werror (a mutant that only warns is still
        # a mutant to kill): the quickest build that runs the suite as CI does. No unity units:
        # a mutant recompiles its own file at -O1 (3 to 6 s), not six of the core's at once.
        cmake -S "$tree" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 \
            -DMAGCALD_BUILD_TESTS=ON -DMAGCALD_WERROR=OFF -DMAGCALD_BUILD_BENCH=OFF -DMAGCALD_UNITY_BUILD=OFF \
            > "$scratch/configure.log" 2>&1 ||
            { cat "$scratch/configure.log" >&2; die "configuring $build failed"; }
    fi
    cmake --build "$build" -j"$jobs" --target "$@"
}

# The object files compiled from a source, to put back after the mutant (so restoring the
# source costs a re-archive and a link, not a compile).
objects_of() {
    local rel=${1#src/}
    # A source compiled inside a unity unit (the core, the CLI) has no object of its own: an
    # object of its name is a leftover of a build from before the unity, and restoring it would
    # leave the unit's mutant in place. Nothing then: the restore's fresh time on the source
    # recompiles the unit.
    if grep -rqlF "/$1\"" "$build" --include='unity_*.cxx' 2>/dev/null; then return 0; fi
    find "$build/src" -path "*.dir/$rel.o" -type f 2>/dev/null
}

# Runs one test spec; prints what failed on stdout. Status 0 when the tests passed.
run_spec() {  # spec log
    local kind=${1%%:*} filter=${1#*:} status=0
    local bin
    bin=$(binary_of "$kind")
    if [ "$filter" = "*" ]; then
        run_sharded "$bin" "$2" || status=$?
    else
        (cd "$build" && timeout "$test_timeout" "$bin" --gtest_filter="$filter" --gtest_color=no) > "$2" 2>&1 || status=$?
    fi
    if [ "$status" -ne 0 ]; then
        if [ "$status" -eq 124 ]; then echo "timeout after ${test_timeout} s"
        elif grep -q '^\[  FAILED  \] [^ ]*\.' "$2"; then
            grep -o '^\[  FAILED  \] [^ ]*\.[^ ,]*' "$2" | sed 's/^\[  FAILED  \] //' | sort -u | head -3 | paste -sd, | sed 's/,/, /g'
        elif [ "$status" -gt 128 ]; then echo "crash (signal $((status - 128)))"
        else echo "exit status $status"; fi
        return 1
    fi
    if ! grep -q '^\[==========\] [1-9][0-9]* tests\? from' "$2"; then echo "the filter matches no test"; return 1; fi
    return 0
}

# A whole suite in shards run side by side (gtest's own sharding: every case runs once), two
# a core as ctest does, most of them wait on a simulated chip or a daemon. The logs are
# joined; the status is the first failing shard's.
run_sharded() {  # binary log
    local shards=$((2 * jobs)) i status=0 pids=()
    for ((i = 0; i < shards; i++)); do
        (cd "$build" && GTEST_TOTAL_SHARDS=$shards GTEST_SHARD_INDEX=$i timeout "$test_timeout" "$1" --gtest_color=no) \
            > "$2.shard$i" 2>&1 &
        pids+=($!)
    done
    for i in "${!pids[@]}"; do
        local s=0
        wait "${pids[i]}" || s=$?
        [ "$status" -ne 0 ] || status=$s
    done
    cat "$2".shard* > "$2"
    rm -f "$2".shard*
    return "$status"
}

# --- main -----------------------------------------------------------------------------------
[ -f "$rules" ] || die "no rules file $rules"
load_rules
if [ "${1:-}" = "--list" ]; then
    for i in "${!names[@]}"; do printf '%-34s %s\n' "${names[i]}" "${whys[i]}"; done
    exit 0
fi
in_namespace=
if [ "${1:-}" = "--in-namespace" ]; then in_namespace=1; shift; fi

selected=()
if [ $# -eq 0 ]; then
    selected=("${!names[@]}")
else
    for wanted in "$@"; do
        found=
        for i in "${!names[@]}"; do [ "${names[i]}" = "$wanted" ] && found=$i; done
        [ -n "$found" ] || die "no mutation named '$wanted' (--list shows them)"
        selected+=("$found")
    done
fi

# How often each rule's find text occurs in its file (counted once: a list has hundreds).
declare -A occurs
for i in "${selected[@]}"; do
    f=$top/${files[i]}
    occurs[$i]=0
    [ ! -f "$f" ] || occurs[$i]=$(occurrences "$f" "${finds[i]}")
done
# A generated list is the record of a draw against an older tree: a rule whose text is gone
# from the tree (the code it mutated was changed or removed since) is STALE, not run and counted
# apart. A curated rule must always apply (checked below).
stale_names=()
if head -1 "$rules" | grep -q '^# Generated by'; then
    applicable=()
    for i in "${selected[@]}"; do
        if [ "${occurs[$i]}" -eq 0 ]; then stale_names+=("${names[i]}"); else applicable+=("$i"); fi
    done
    selected=("${applicable[@]}")
fi
stale=${#stale_names[@]}

if [ -z "$in_namespace" ]; then
    # The rules must match the tree they are run on: each find text exactly once, in a source
    # file or a project header (a header's includers all recompile, twice: mutant and restore).
    for i in "${selected[@]}"; do
        [ -f "$top/${files[i]}" ] || die "mutation '${names[i]}': no file ${files[i]}"
        [[ "${files[i]}" == src/*.cpp || "${files[i]}" == include/magcald/*.hpp ]] ||
            die "mutation '${names[i]}': only src/**/*.cpp and include/magcald/**/*.hpp files can be mutated"
        [ "${occurs[$i]}" -eq 1 ] ||
            die "mutation '${names[i]}': its find text occurs ${occurs[$i]} times in ${files[i]} (must be exactly once)"
    done
    mkdir -p "$scratch"
    scratch=$(cd "$scratch" && pwd)
    exec 9> "$scratch/lock"
    flock -n 9 || die "another run is using $scratch"
    echo "== syncing $scratch/tree"
    sync_tree
    if [ ! -f "$scratch/build/CMakeCache.txt" ]; then
        rm -rf "$scratch/build" "$scratch/build.new" "$scratch/view"
        seed=${MUTANTS_SEED_BUILD:-}
        if [ -z "$seed" ] && grep -qs '^MAGCALD_BUILD_TESTS:BOOL=ON' "$top/build/CMakeCache.txt"; then seed=$top/build; fi
        if [ -n "$seed" ] && [ "$seed" != none ]; then
            if unshare --mount --propagation private true 2>/dev/null; then seed_build "$seed"
            else echo "== no mount namespace here (unshare -m needs root): building the scratch tree from nothing"; fi
        fi
    fi
    if [ -f "$scratch/view" ]; then
        # The build names another tree's paths: see the copies there, in a namespace of our own.
        export MUTANTS_DIR=$scratch
        exec unshare --mount --propagation private -- "$0" --rules "$rules" ${named_only:+--named} --in-namespace "$@"
    fi
    tree=$scratch/tree build=$scratch/build
else
    # Mounts made here are seen by this process and its children only. The scratch directory is
    # reached through /mnt first: the mounts below may hide its real path.
    real_scratch=$MUTANTS_DIR
    { read -r view_src; read -r view_build; } < "$real_scratch/view"
    mount -t tmpfs mutants /mnt
    mkdir -p /mnt/scratch
    mount --bind "$real_scratch" /mnt/scratch
    scratch=/mnt/scratch
    mount --bind "$scratch/tree" "$view_src"
    mkdir -p "$view_build"
    mount --bind "$scratch/build" "$view_build"
    tree=$view_src build=$view_build
    cd /
fi

SECONDS=0
declare -A kinds=() specs=()
for i in "${selected[@]}"; do
    for spec in $(specs_of "$i"); do
        [[ "$spec" == *:* ]] || die "mutation '${names[i]}': test spec '$spec' is not KIND:FILTER"
        kinds[${spec%%:*}]=1
        specs[$spec]=1
    done
done
targets=()
for kind in "${!kinds[@]}"; do targets+=("$(target_of "$kind")"); done
echo "== building the unmutated tree (${targets[*]})"
configure_and_build "${targets[@]}" > "$scratch/build.log" 2>&1 ||
    { tail -30 "$scratch/build.log" >&2; die "the unmutated tree does not build (log: $scratch/build.log)"; }

# A test that fails without any mutation kills nothing: every spec must pass first.
echo "== the tests on the unmutated tree"
for spec in "${!specs[@]}"; do
    if ! why=$(run_spec "$spec" "$scratch/baseline.log"); then
        tail -30 "$scratch/baseline.log" >&2
        die "'$spec' fails on the unmutated tree ($why): fix that first"
    fi
done

killed=0 survived=0 invalid=0 equivalent=0
survivors=()
saved_objects=()
restore() {  # relative path of the mutated source
    local o
    cp -p "$scratch/saved/source" "$tree/$1"
    for o in "${saved_objects[@]}"; do
        cp -p "$scratch/saved/$(basename "$o")" "$o"
        touch "$o"  # newer than the archive that took the mutant: re-archived, relinked
    done
    # Without a saved object, a fresh time on the source makes make recompile it.
    [ ${#saved_objects[@]} -gt 0 ] || touch "$tree/$1"
}
echo "== mutations"
for n in "${stale_names[@]}"; do printf 'STALE       %-34s its text is gone from the tree: not run\n' "$n"; done
for i in "${selected[@]}"; do
    rel=${files[i]}
    rm -rf "$scratch/saved" && mkdir -p "$scratch/saved"
    cp -p "$tree/$rel" "$scratch/saved/source"
    mapfile -t saved_objects < <(objects_of "$rel")
    for o in "${saved_objects[@]}"; do cp -p "$o" "$scratch/saved/$(basename "$o")"; done
    trap 'restore '"$rel" EXIT
    apply_mutation "$tree/$rel" "${finds[i]}" "${replaces[i]}"

    mutation_targets=()
    for spec in $(specs_of "$i"); do mutation_targets+=("$(target_of "${spec%%:*}")"); done
    log=$scratch/log-${names[i]}
    if ! configure_and_build "${mutation_targets[@]}" > "$log.build" 2>&1; then
        error=$(grep -m1 'error:' "$log.build" | sed 's/^.*error: //' | cut -c1-100 || true)
        if [ -z "$error" ] && grep -q '/magcald introspect' "$log.build"; then
            # It compiled and linked; the build's own run of the real binary (the D-Bus
            # introspection XML is `magcald introspect`) failed on it.
            printf 'KILLED      %-34s by the build: magcald introspect failed\n' "${names[i]}"
            killed=$((killed + 1))
        elif [ -n "$error" ]; then
            printf 'INVALID     %-34s does not compile: %s\n' "${names[i]}" "$error"
            invalid=$((invalid + 1))
        else
            printf 'INVALID     %-34s does not build: %s\n' "${names[i]}" \
                "$(grep -m1 '^FAILED: ' "$log.build" | cut -c9-100 || true)"
            invalid=$((invalid + 1))
        fi
    else
        verdict=
        for spec in $(specs_of "$i"); do
            if ! why=$(run_spec "$spec" "$log.test"); then verdict="by ${spec%%:*}: $why"; break; fi
        done
        if [ -n "$verdict" ]; then
            printf 'KILLED      %-34s %s\n' "${names[i]}" "$verdict"
            killed=$((killed + 1))
        elif reason=$(equivalent_reason "$i") && [ -n "$reason" ]; then
            printf 'EQUIVALENT  %-34s %s\n' "${names[i]}" "$reason"
            equivalent=$((equivalent + 1))
        else
            printf 'SURVIVED    %-34s %s (%s)\n' "${names[i]}" "${whys[i]}" "$(specs_of "$i")"
            survived=$((survived + 1))
            survivors+=("${names[i]}")
        fi
    fi
    restore "$rel"
    trap - EXIT
done
# Leave the scratch build matching the tree, so the next run starts from an unmutated build.
configure_and_build "${targets[@]}" > "$scratch/build.log" 2>&1 || true

total=$((killed + survived + invalid + equivalent))
echo "${SECONDS} s; killed $killed, survived $survived${survivors[*]:+ (${survivors[*]})}, equivalent $equivalent, invalid $invalid$([ "$stale" -eq 0 ] || echo ", stale $stale (not run)")"
echo "mutation score: $killed of $total killed"
judged=$((killed + survived))
[ "$judged" -eq 0 ] || echo "of the $judged that compile and are not equivalent: $((100 * killed / judged)) % killed"
# A curated rule that does not compile is a broken rule; a generated one is the generator's
# guess (a matrix divided by a matrix), counted apart.
allowed_invalid=0
[ "$rules" = "$top/tools/mutants/mutations.txt" ] || allowed_invalid=$invalid
[ "$survived" -eq 0 ] && [ "$invalid" -le "$allowed_invalid" ]
exit
}
