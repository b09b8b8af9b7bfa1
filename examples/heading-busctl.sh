#!/bin/sh
# Prints magcald's heading with nothing but busctl (systemd's D-Bus tool): once, or with
# --follow every time it changes (polled twice a second: busctl cannot wait for a signal
# without monitor rights; `magcald watch` or examples/heading.py get the changes as they come).
#
# Run it:
#   examples/heading-busctl.sh                     # once, from the system bus
#   examples/heading-busctl.sh --follow            # every change, until Ctrl-C
#   MAGCALD_BUS=session examples/heading-busctl.sh # the session bus
#   MAGCALD_BUS=unix:path=/run/x examples/heading-busctl.sh   # another bus, by its address
# Prints "heading 123.457" (busctl's six significant digits), or "no heading (State)" while the
# daemon has none (NaN).
set -eu
case ${MAGCALD_BUS:-system} in
    system) where=--system ;;
    session) where=--user ;;
    *) where=--address=$MAGCALD_BUS ;;
esac
object="org.magcald.Magnetometer1 /org/magcald/Magnetometer1 org.magcald.Magnetometer1"
show() {
    # Two properties in one call: "d 123.457" then "s "running"". busctl says what is wrong
    # (no such bus, nobody owns the name) on stderr, and the script stops with its status.
    reply=$(busctl "$where" get-property $object Heading State) || return
    heading=$(printf '%s\n' "$reply" | sed -n '1s/^d //p')
    state=$(printf '%s\n' "$reply" | sed -n '2s/^s //p')
    case $heading in
        nan | -nan) echo "no heading ($state)" ;;
        *) echo "heading $heading" ;;
    esac
}
if [ "${1:-}" != --follow ]; then
    show
    exit
fi
last=
while :; do
    now=$(show) || exit
    [ "$now" = "$last" ] || { echo "$now"; last=$now; }
    sleep 0.5
done
