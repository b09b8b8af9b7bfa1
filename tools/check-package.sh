#!/usr/bin/env bash
# Installs a magcald .deb the way a user does (apt-get install ./magcald_*.deb), checks the
# installed package, purges it and checks that nothing is left but what Debian policy allows
# (the magcald system user; the i2c group it may have created). For CI, on a throw-away
# machine: it really installs into /. Usage: tools/check-package.sh [PACKAGE.deb]
# (default: the one tools/package.sh built in build-package-amd64/). Root, or a user with sudo.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
if [ "$(id -u)" -ne 0 ]; then
    exec sudo -- "$0" "$@"
fi
deb=${1:-$(ls "$top"/build-package-amd64/magcald_*.deb 2>/dev/null | head -n 1)}
[ -f "$deb" ] || { echo "tools/check-package.sh: no package (run tools/package.sh first)" >&2; exit 2; }
deb=$(cd "$(dirname "$deb")" && pwd)/$(basename "$deb")
version=$(dpkg-deb --field "$deb" Version)
export DEBIAN_FRONTEND=noninteractive

fail() { echo "tools/check-package.sh: FAIL: $*" >&2; exit 1; }
if dpkg-query -W -f='${db:Status-Abbrev}' magcald 2>/dev/null | grep -q '^.[ic]'; then
    fail "magcald is already installed here; this check needs a machine without it"
fi

# Every path on the file systems a package touches, but the package manager's own state.
snapshot() {
    find /etc /usr /var /opt /srv -xdev \
        \( -path /var/cache -o -path /var/lib/apt -o -path /var/lib/dpkg -o -path /var/log \
           -o -path /var/tmp -o -path /var/backups \) -prune -o -print 2>/dev/null | sort
}
before=$(mktemp); after=$(mktemp); trap 'rm -f "$before" "$after"' EXIT
snapshot >"$before"

echo "== install $deb"
apt-get install -y --no-install-recommends "$deb" >/dev/null

echo "== installed layout"
expected=(
    /usr/bin/magcald
    /usr/lib/systemd/system/magcald.service
    /usr/lib/sysusers.d/magcald.conf
    /usr/share/dbus-1/system.d/org.magcald.Magnetometer1.conf
    /usr/share/dbus-1/system.d/magcald-sensorproxy.conf
    /usr/share/dbus-1/interfaces/org.magcald.Magnetometer1.xml
    /usr/share/magcald/WMM2025.COF
    /etc/magcald/magcald.conf
    /usr/share/man/man8/magcald.8.gz
    /usr/share/man/man5/magcald.conf.5.gz
    /usr/share/bash-completion/completions/magcald
    /usr/share/doc/magcald/copyright
    /usr/share/doc/magcald/changelog.gz
    /usr/share/lintian/overrides/magcald
)
listed=$(dpkg -L magcald)
for path in "${expected[@]}"; do
    [ -e "$path" ] || fail "$path is not installed"
    grep -qxF "$path" <<<"$listed" || fail "$path is not in the package's file list"
done
[ "$(dpkg-query -W -f='${Conffiles}' magcald | awk '{ print $1 }')" = /etc/magcald/magcald.conf ] ||
    fail "the conffiles are not exactly /etc/magcald/magcald.conf: $(dpkg-query -W -f='${Conffiles}' magcald)"
[ "$(stat -c %a /usr/bin/magcald)" = 755 ] || fail "/usr/bin/magcald mode $(stat -c %a /usr/bin/magcald)"
depends=$(dpkg-query -W -f='${Depends}' magcald)
for lib in libc6 libstdc++6 libsystemd0 libi2c0 libfmt9; do  # from dpkg-shlibdeps
    grep -q "$lib" <<<"$depends" || fail "Depends lacks $lib: $depends"
done
grep -q 'interface name="org.magcald.Magnetometer1"' /usr/share/dbus-1/interfaces/org.magcald.Magnetometer1.xml ||
    fail "the interface XML does not describe org.magcald.Magnetometer1"
xmllint_ok=1; command -v xmllint >/dev/null || xmllint_ok=0
[ $xmllint_ok = 0 ] || xmllint --noout /usr/share/dbus-1/system.d/org.magcald.Magnetometer1.conf \
    /usr/share/dbus-1/system.d/magcald-sensorproxy.conf

echo "== the user (sysusers) and the enabled service (deb-systemd-helper)"
id magcald >/dev/null 2>&1 || fail "the magcald user was not created"
id -nG magcald | tr ' ' '\n' | grep -qx i2c || fail "magcald is not in group i2c: $(id -nG magcald)"
[ -L /etc/systemd/system/multi-user.target.wants/magcald.service ] ||
    fail "magcald.service is not enabled (no multi-user.target.wants link)"

echo "== magcald --version"
got=$(magcald --version)
[ "$got" = "${version%%-*}" ] || fail "magcald --version says '$got', the package is $version"
echo "$got"
# The compiled-in data directory is the installed one: `field` finds the WMM file by itself.
field=$(env -u MAGCALD_WMM_FILE magcald field --latitude 52 --longitude 0 --date 2026-01-01) ||
    fail "magcald field does not find the installed WMM file"
echo "magcald field at 52N 0E, 2026-01-01: $field"

echo "== man pages and completion"
if command -v man >/dev/null; then
    [ "$(man -w magcald)" = /usr/share/man/man8/magcald.8.gz ] || fail "man -w magcald: $(man -w magcald 2>&1)"
    [ "$(man -w magcald.conf)" = /usr/share/man/man5/magcald.conf.5.gz ] || fail "man -w magcald.conf: $(man -w magcald.conf 2>&1)"
    MANWIDTH=80 man magcald.conf 2>/dev/null | grep -q 'SampleRate=' || fail "man magcald.conf does not show SampleRate="
    echo "man magcald, man magcald.conf: found and rendered"
else
    echo "man is not installed here: the pages' presence only"
fi
# bash-completion loads it on demand, by the command's name, from its completionsdir.
if [ -r /usr/share/bash-completion/bash_completion ]; then
    bash -c '. /usr/share/bash-completion/bash_completion; __load_completion magcald && complete -p magcald' |
        grep -q -- '-F _magcald' || fail "bash-completion does not load the magcald completion"
    echo "bash-completion loads _magcald for magcald"
fi

echo "== systemd-analyze verify"
systemd-analyze verify /usr/lib/systemd/system/magcald.service
echo "ok"

echo "== purge"
apt-get purge -y magcald >/dev/null
dpkg-query -W -f='${db:Status-Abbrev}' magcald 2>/dev/null | grep -q '^.[ic]' && fail "magcald still installed after purge"
snapshot >"$after"
# New paths dpkg does not own are leftovers. Allowed: directories (now empty) that the systemd
# helpers create for every package and keep (their state directories, .wants folders).
leftover=$(comm -13 "$before" "$after" | while read -r path; do
    dpkg -S "$path" >/dev/null 2>&1 && continue
    if [ -d "$path" ] && [ -z "$(ls -A "$path")" ] &&
       [[ $path == /etc/systemd/system/* || $path == /var/lib/systemd/* ]]; then
        continue
    fi
    echo "$path"
done)
[ -z "$leftover" ] || fail "left after purge: $(echo $leftover)"
echo "nothing left but the magcald user (Debian policy keeps system users): $(getent passwd magcald)"
echo "== package check passed"
