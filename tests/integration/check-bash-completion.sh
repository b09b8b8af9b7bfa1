#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The bash completion (packaging/completion/magcald), loaded as bash-completion loads it, asked
# what bash asks it (COMP_WORDS split at bash's word breaks, COMP_CWORD, COMP_LINE, COMP_POINT;
# then _magcald; then COMPREPLY), against the real binary: its subcommands and each one's
# options from --help, the --method, --chip, --accel-chip values from its own refusals, the
# simulated devices from its refusal of an unknown "sim:" name, and device nodes on a glob.
# Usage: check-bash-completion.sh MAGCALD_BINARY COMPLETION_FILE
set -euo pipefail
magcald=${1:?usage: check-bash-completion.sh MAGCALD_BINARY COMPLETION_FILE}
completion=${2:?usage: check-bash-completion.sh MAGCALD_BINARY COMPLETION_FILE}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0 checked=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# MAGCALD_COMPLETION_ALONE=1: the file sourced without bash-completion (its own fallback).
if [ "${MAGCALD_COMPLETION_ALONE:-0}" != 1 ] && [ -r /usr/share/bash-completion/bash_completion ]; then
    # bash_completion's own code is not written for set -eu.
    set +eu
    # shellcheck source=/dev/null
    . /usr/share/bash-completion/bash_completion
    set -eu
else
    echo "note: without bash-completion: the completion runs on its own fallback"
fi
# shellcheck source=/dev/null
. "$completion"
complete -p magcald | grep -q -- '-F _magcald' || { echo "FAIL: the file does not register _magcald for magcald" >&2; exit 1; }

# LINE: completes at the end of LINE as bash would (words split at COMP_WORDBREAKS' ':' and
# '=', which bash keeps as words of their own); sets reply to COMPREPLY, one per line.
reply=""
complete_line() {
    local line=$1
    COMP_LINE=$line COMP_POINT=${#line} COMP_TYPE=9 COMP_KEY=9
    COMP_WORDS=()
    local rest=$line word=""
    while [ -n "$rest" ]; do
        local c=${rest:0:1}
        rest=${rest:1}
        case $c in
            ' ') [ -n "$word" ] && COMP_WORDS+=("$word"); word="" ;;
            ':' | '=') [ -n "$word" ] && COMP_WORDS+=("$word"); COMP_WORDS+=("$c"); word="" ;;
            *) word+=$c ;;
        esac
    done
    # The word being completed: the last one, or an empty one after a space.
    if [ -n "$word" ]; then
        COMP_WORDS+=("$word")
    elif [[ $line == *' ' ]]; then
        COMP_WORDS+=("")
    fi
    COMP_CWORD=$((${#COMP_WORDS[@]} - 1))
    COMPREPLY=()
    set +eu
    _magcald magcald "${COMP_WORDS[COMP_CWORD]}" "${COMP_WORDS[COMP_CWORD - 1]}"
    set -eu
    reply=$(printf '%s\n' "${COMPREPLY[@]}")
    checked=$((checked + 1))
}
expect_all() {  # LINE WORD...: each WORD is offered for LINE
    local line=$1 want
    shift
    complete_line "$line"
    for want; do
        grep -qxF -- "$want" <<<"$reply" || fail "'$line<TAB>' does not offer '$want' (offers: ${reply//$'\n'/ })"
    done
}
expect_only() {  # LINE WORD...: exactly the WORDs are offered
    local line=$1
    shift
    complete_line "$line"
    local got want
    got=$(sort <<<"$reply")
    want=$(printf '%s\n' "$@" | sort)
    [ "$got" = "$want" ] || fail "'$line<TAB>' offers '${got//$'\n'/ }', expected '${want//$'\n'/ }'"
}

# Subcommands and their options, from the binary's help.
top_help=$("$magcald" --help)
mapfile -t commands < <(awk '/^Subcommands:/ { on = 1; next } on && /^  [a-z]/ { print $1 }' <<<"$top_help")
[ "${#commands[@]}" -ge 8 ] || { echo "FAIL: only ${#commands[@]} subcommands in magcald --help" >&2; exit 1; }
expect_all "magcald " "${commands[@]}"
expect_all "magcald " status watch  # planned (issue #21): completed ahead of the code
expect_only "magcald ca" calibrate
expect_only "magcald -" --help --version
options_seen=0
for command in "${commands[@]}"; do
    mapfile -t options < <("$magcald" "$command" --help | sed -nE 's/^  (-[a-zA-Z],)?(--[a-z0-9-]+).*/\2/p')
    options_seen=$((options_seen + ${#options[@]}))
    expect_all "magcald $command --" "${options[@]}"
    # Nothing the subcommand does not take: its options are exactly the help's.
    expect_only "magcald $command --" "${options[@]}"
done
[ "$options_seen" -ge 50 ] || { echo "FAIL: only $options_seen options in the subcommands' help" >&2; exit 1; }
# An option already given does not stop the others, and the subcommand is found after one.
expect_all "magcald read --count 5 --" --device --calibration

# Values, each list from the binary's refusal of a wrong one ("bogus not in {a,b,c}").
values_of() {  # ARGS...: the {...} list in the binary's refusal
    "$magcald" "$@" 2>&1 | sed -nE 's/.*not in \{([^}]*)\}.*/\1/p' | tr ',' '\n'
}
mapfile -t methods < <(values_of fit --method bogus --input x --output y)
[ "${#methods[@]}" -ge 5 ] || fail "magcald fit did not list its methods: ${methods[*]}"
expect_only "magcald fit --method " "${methods[@]}"
mapfile -t methods < <(values_of calibrate --method bogus)
expect_only "magcald calibrate --method " "${methods[@]}"
expect_only "magcald calibrate --method s" seed six-face
expect_only "magcald fit --method=hy" hybrid
mapfile -t accels < <(values_of fit --method auto --input x --output y --accel-chip bogus)
[ "${#accels[@]}" -ge 4 ] || fail "magcald fit did not list its accelerometers: ${accels[*]}"
expect_only "magcald fit --accel-chip " "${accels[@]}"
# --chip: "unknown chip (supported: auto, HMC5883L, QMC5883L)", completed in lower case.
mapfile -t chips < <("$magcald" read --device sim --chip bogus 2>&1 | sed -nE 's/.*supported: ([^)]*)\).*/\1/p' |
                     tr -d ' ' | tr ',' '\n' | tr '[:upper:]' '[:lower:]')
[ "${#chips[@]}" -ge 3 ] || fail "magcald read did not list its chips: ${chips[*]}"
expect_only "magcald read --chip " "${chips[@]}"
expect_only "magcald read --accel " auto none mpu6050 mpu6500 mpu9250 adxl345
expect_all "magcald run --bus " system session

# Devices: the simulated boards the binary names when refusing an unknown one, and the nodes.
mapfile -t sims < <("$magcald" read --device sim:bogus --count 1 2>&1 | sed -nE 's/^magcald: .*\(use ([^)]*)\).*/\1/p' |
                    grep -oE 'sim(:[a-z0-9]+)?' | sort -u)
[ "${#sims[@]}" -ge 6 ] || fail "magcald read --device sim:bogus did not name the simulated boards: ${sims[*]}"
mkdir "$work/dev"
: >"$work/dev/i2c-1"
: >"$work/dev/i2c-20"
_magcald_i2c_glob="$work/dev/i2c-*"
expect_only "magcald read --device " "${sims[@]}" "$work/dev/i2c-1" "$work/dev/i2c-20"
expect_only "magcald selftest --device $work/dev/i2c-2" "$work/dev/i2c-20"
# After "sim:" bash has already put "sim:" on the line: the completions are what follows it.
expect_only "magcald run --device sim:gy" gy271 gy87 gy85
expect_only "magcald calibrate --device sim:q" qmc5883l
rm "$work/dev/i2c-1" "$work/dev/i2c-20"
expect_only "magcald read --device " "${sims[@]}"
# Files for the options that take one.
: >"$work/samples.csv"
expect_all "magcald fit --input $work/sam" "$work/samples.csv"
# Nothing for a number.
expect_only "magcald read --count "

echo "bash completion: $checked completions checked"
if [ "$failures" -gt 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
