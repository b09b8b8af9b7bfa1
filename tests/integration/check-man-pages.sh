#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The man pages mention everything the program accepts, asked of the real binary:
#  - magcald(8): every subcommand `magcald --help` lists has a "## magcald SUB" heading in
#    docs/man/magcald.8.scd, and every long option `magcald SUB --help` lists is a "*--opt*"
#    item under it (--help and --version under OPTIONS);
#  - magcald.conf(5): every [Section] Key= the config parser accepts is a "*Key=*" item under
#    "## [Section]" in docs/man/magcald.conf.5.scd, and in the sample config conf/magcald.conf
#    under its [Section] (commented or not).
# The accepted sections and keys come from the binary too: its refusal of an unknown section
# lists the sections, and its refusal of an unknown key in a section lists that section's keys
# (the unit test ServiceConfigKeys.TheRefusalsListExactlyTheSectionsAndKeysTheParserTakes keeps
# those lists equal to what the parser takes). A documented key the parser refuses fails too.
# Both ways; a documented section or subcommand named in the page's
# "magcald-doc-check: pending-..." line may be missing from the binary (documented ahead of
# its branch), and must be removed from that line once it is there.
# Usage: check-man-pages.sh MAGCALD_BINARY SOURCE_DIR
set -euo pipefail
magcald=${1:?usage: check-man-pages.sh MAGCALD_BINARY SOURCE_DIR}
top=${2:?usage: check-man-pages.sh MAGCALD_BINARY SOURCE_DIR}
page8=$top/docs/man/magcald.8.scd
page5=$top/docs/man/magcald.conf.5.scd
sample=$top/conf/magcald.conf
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
# WORD ITEM...: whether WORD is one of the ITEMs (no `printf | grep -q`: grep leaving early
# fails the printf with SIGPIPE, and pipefail turns a match into a miss now and then).
contains() {
    local word=$1 item
    shift
    for item; do [ "$item" = "$word" ] && return 0; done
    return 1
}
need_at_least() {  # WHAT COUNT MIN: the check must have looked at something
    [ "$2" -ge "$3" ] || { echo "FAIL: only $2 $1 found (at least $3 expected): the check would check nothing" >&2; exit 1; }
}

# ---- magcald(8) ----------------------------------------------------------------------------
# The subcommands: the lines under "Subcommands:" that start with two spaces and a name.
top_help=$("$magcald" --help)
mapfile -t commands < <(awk '/^Subcommands:/ { on = 1; next } on && /^  [a-z]/ { print $1 }' <<<"$top_help")
need_at_least subcommands "${#commands[@]}" 8
# "SUB OPTION" pairs the page documents: "*--opt*" items below "## magcald SUB" (before the
# next heading), and "- OPTION" for the global ones under "# OPTIONS".
documented8=$(awk '
    /^# / { command = ($0 == "# OPTIONS") ? "-" : ""; next }
    /^## magcald / { command = $3; print command " HEADING"; next }
    /^## / { command = ""; next }
    command != "" && match($0, /^\*(-[a-zA-Z]\*, \*)?--[a-z0-9-]+\*/) {
        item = substr($0, RSTART, RLENGTH); gsub(/\*/, "", item); sub(/^-[a-zA-Z], /, "", item)
        print command " " item
    }' "$page8")
pending_commands=$(sed -n 's/^; magcald-doc-check: pending-commands //p' "$page8")
options_checked=0
for command in "${commands[@]}"; do
    grep -qxF "$command HEADING" <<<"$documented8" || fail "magcald.8.scd has no '## magcald $command' heading"
    # The option lines of the help: two spaces, then "-h,--help" or "--option".
    help=$("$magcald" "$command" --help)
    mapfile -t options < <(sed -nE 's/^  (-[a-zA-Z],)?(--[a-z0-9-]+).*/\2/p' <<<"$help")
    [ "${#options[@]}" -gt 0 ] || fail "magcald $command --help lists no option"
    for option in "${options[@]}"; do
        options_checked=$((options_checked + 1))
        [ "$option" = --help ] && continue  # every subcommand has it: documented under OPTIONS
        grep -qxF -- "$command $option" <<<"$documented8" ||
            fail "magcald $command $option is not documented under '## magcald $command' in magcald.8.scd"
    done
    # Documented options the binary does not have (stale page), unless the subcommand is pending.
    while read -r option; do
        grep -qE -- "^  (-[a-zA-Z],)?$option( |$)" <<<"$help" ||
            fail "magcald.8.scd documents magcald $command $option, which magcald $command --help does not list"
    done < <(awk -v c="$command" '$1 == c && $2 != "HEADING" { print $2 }' <<<"$documented8")
done
need_at_least "long options in the subcommands' --help" "$options_checked" 50
for global in --help --version; do
    grep -q -- "$global" <<<"$top_help" || fail "magcald --help does not list $global"
    grep -qxF -- "- $global" <<<"$documented8" || fail "magcald $global is not documented under OPTIONS in magcald.8.scd"
done
# A documented subcommand the binary lacks must be a pending one, and a pending one must lack.
while read -r command; do
    if contains "$command" "${commands[@]}"; then
        ! grep -qw -- "$command" <<<"$pending_commands" ||
            fail "magcald $command exists now: remove it from the pending-commands line of magcald.8.scd"
    else
        grep -qw -- "$command" <<<"$pending_commands" ||
            fail "magcald.8.scd documents 'magcald $command', which magcald --help does not list"
    fi
done < <(awk '$2 == "HEADING" { print $1 }' <<<"$documented8")
echo "magcald(8): ${#commands[@]} subcommands, $options_checked options checked (${SECONDS} s)"

# ---- magcald.conf(5) -----------------------------------------------------------------------
# One probe: [SECTION] KEY=VALUE, then an unknown section that stops the parse there. Sets
# result to "unknown-section", "unknown-key" or "known" (the key's own line did not say
# "unknown"). No subshell.
result=""
probe() {  # SECTION KEY
    printf '[%s]\n%s=%s\n[ZzzNoSuchSection]\nZzz=1\n' "$1" "$2" "magcald-probe" >"$work/probe.conf"
    "$magcald" run --config "$work/probe.conf" --bus unix:path=/nonexistent >"$work/probe.out" 2>&1 || true
    local out=""
    IFS= read -r -d '' out <"$work/probe.out" || true
    case $out in
        *"probe.conf:2: [$1] $2="*"unknown section"*) result=unknown-section ;;
        *"probe.conf:2: [$1] $2="*"unknown key in [$1]"*) result=unknown-key ;;
        *"probe.conf:"[34]": [ZzzNoSuchSection]"*|*"probe.conf:2: [$1] $2="*) result=known ;;
        *) result="unexpected: $out" ;;
    esac
}
# The probe itself can tell: a made-up key is unknown, a made-up section too, a real key known.
probe Sensor ZzzNoSuchKey
[ "$result" = unknown-key ] || { echo "FAIL: the probe does not see an unknown key as unknown: $result" >&2; exit 1; }
probe ZzzNoSuchSection2 Device
[ "$result" = unknown-section ] || { echo "FAIL: the probe does not see an unknown section: $result" >&2; exit 1; }
probe Sensor Device
[ "$result" = known ] || { echo "FAIL: the probe does not see [Sensor] Device as known: $result" >&2; exit 1; }

# "SECTION KEY" pairs the page documents, and the sample config's.
documented5=$(awk '
    /^## \[[A-Za-z0-9]+\]/ { section = substr($2, 2, length($2) - 2); print section " HEADING"; next }
    /^#/ { section = ""; next }
    section != "" && match($0, /^\*[A-Za-z0-9]+=\*/) { print section " " substr($0, 2, RLENGTH - 3) }' "$page5")
in_sample=$(awk '
    /^#?\[[A-Za-z0-9]+\]/ { section = $0; sub(/^#?\[/, "", section); sub(/\].*/, "", section); next }
    section != "" && match($0, /^#?[A-Za-z0-9]+=/) { key = substr($0, 1, RLENGTH - 1); sub(/^#/, "", key); print section " " key }' "$sample")
pending_sections=$(sed -n 's/^; magcald-doc-check: pending-sections //p' "$page5")
# The sections, as the binary names them when it refuses one ("expected [Sensor], [Compass],
# ... or [Compat]"), and each section's keys, as it names them when it refuses a key there
# ("unknown key in [Sensor] (expected Device, Address, ... or MountRotation)"). That these lists
# are exactly what the parser takes is the unit test
# ServiceConfigKeys.TheRefusalsListExactlyTheSectionsAndKeysTheParserTakes (every quoted word of
# the parser's source, tried in-process in every section): here each is asked of the binary.
listed() {  # the "A, B or C" inside the last "(expected ...)" of the probe's output, one a line
    sed -nE 's/.*\(expected (.*)\)$/\1/p' "$work/probe.out" | sed -E 's/, | or /\n/g'
}
"$magcald" run --config "$work/probe.conf" --bus unix:path=/nonexistent >"$work/probe.out" 2>&1 || true
named_sections=$(listed | tr -d '[]')
sections=()
while read -r section; do
    [ -n "$section" ] || continue
    probe "$section" ZzzNoSuchKey
    if [ "$result" = unknown-key ]; then
        sections+=("$section")
    else
        fail "the binary names the section [$section] when refusing one, but does not accept it: $result"
    fi
done <<<"$named_sections"
[ -n "$named_sections" ] || fail "the binary's refusal of an unknown section names no section: $(cat "$work/probe.out")"
need_at_least "config sections the parser accepts" "${#sections[@]}" 7
accepted=()
for section in "${sections[@]}"; do
    probe "$section" ZzzNoSuchKey
    mapfile -t keys < <(listed)
    [ "${#keys[@]}" -gt 0 ] || fail "the refusal of an unknown key in [$section] lists no key: $(cat "$work/probe.out")"
    for key in "${keys[@]}"; do accepted+=("$section $key"); done
done
need_at_least "config keys the parser accepts" "${#accepted[@]}" 30
for pair in "${accepted[@]}"; do
    read -r section key <<<"$pair"
    grep -qxF "$pair" <<<"$documented5" ||
        fail "[$section] $key= is accepted by the parser but not documented under '## [$section]' in magcald.conf.5.scd"
    grep -qxF "$pair" <<<"$in_sample" ||
        fail "[$section] $key= is accepted by the parser but not in the sample config conf/magcald.conf under [$section]"
done
# Documented keys the parser refuses: stale, unless their section is pending (and absent).
while read -r section key; do
    if contains "$section" "${sections[@]}"; then
        if [ "$key" = HEADING ]; then
            ! grep -qw -- "$section" <<<"$pending_sections" ||
                fail "[$section] exists now: remove it from the pending-sections line of magcald.conf.5.scd"
            continue
        fi
        contains "$section $key" "${accepted[@]}" ||
            fail "magcald.conf.5.scd documents [$section] $key=, which the parser refuses"
    else
        grep -qw -- "$section" <<<"$pending_sections" ||
            fail "magcald.conf.5.scd documents the section [$section], which the parser refuses"
    fi
done <<<"$documented5"
echo "magcald.conf(5): ${#sections[@]} sections, ${#accepted[@]} keys accepted by the parser, each documented (${SECONDS} s in all)"

if [ "$failures" -gt 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "man pages complete"
