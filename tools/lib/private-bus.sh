# Sourced by tools/demo.sh and bench/daemon_bench.sh: a private dbus-daemon and
# `magcald run` on it, both stopped (and the work folder removed) when the script exits.
#   start_private_bus              sets $work (a temp folder) and $address (the bus address)
#   start_daemon MAGCALD CONFIG [DEVICE]  runs MAGCALD run --device DEVICE (default sim) on it,
#                                  sets $daemon_pid
#   wait_until_running             waits (10 s at most) for State "running"
# $object holds busctl's "NAME PATH INTERFACE" arguments for the daemon's object.

object="org.magcald.Magnetometer1 /org/magcald/Magnetometer1 org.magcald.Magnetometer1"
bus_pid= daemon_pid= work=

stop_private_bus() {
    [ -n "$daemon_pid" ] && kill "$daemon_pid" 2>/dev/null && wait "$daemon_pid" 2>/dev/null || true
    [ -n "$bus_pid" ] && kill "$bus_pid" 2>/dev/null && wait "$bus_pid" 2>/dev/null || true
    [ -n "$work" ] && rm -rf "$work"
}

start_private_bus() {
    work=$(mktemp -d /tmp/magcald-XXXXXX)
    trap stop_private_bus EXIT INT TERM
    # A private session-type bus; its address is the first line it prints.
    dbus-daemon --session --nofork --print-address=3 3>"$work/address" 2>"$work/dbus.log" &
    bus_pid=$!
    for _ in $(seq 50); do [ -s "$work/address" ] && break; sleep 0.1; done
    address=$(head -n1 "$work/address")
    if [ -z "$address" ]; then
        echo "dbus-daemon gave no address:" >&2
        cat "$work/dbus.log" >&2
        exit 1
    fi
}

start_daemon() {  # MAGCALD CONFIG [DEVICE]
    "$1" run --device "${3:-sim}" --bus "$address" --config "$2" 2>"$work/magcald.log" &
    daemon_pid=$!
}

wait_until_running() {
    for _ in $(seq 100); do
        [ "$(busctl --address="$address" get-property $object State 2>/dev/null)" = 's "running"' ] && return 0
        sleep 0.1
    done
    echo "magcald did not reach State running; its log:" >&2
    cat "$work/magcald.log" >&2
    exit 1
}
