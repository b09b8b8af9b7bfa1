#!/usr/bin/python3
"""Prints magcald's heading, then again each time it changes.

A D-Bus client of the daemon (org.magcald.Magnetometer1) with GLib's Gio, from Debian's
python3-gi package (apt install python3-gi). Gio.DBusProxy caches the properties, follows
PropertiesChanged, and takes signals only from the name's current owner.

Run it (Debian's own /usr/bin/python3, which python3-gi is for):
    examples/heading.py                          # the system bus (the installed daemon)
    examples/heading.py session                  # the session bus
    MAGCALD_BUS=unix:path=/run/x examples/heading.py   # another bus, by its address
(the first argument wins over MAGCALD_BUS). One line a change, e.g.
    heading 123.45 magnetic, 125.95 true (running)
Ctrl-C stops it.
"""
import math
import os
import signal
import sys

from gi.repository import Gio, GLib

NAME = INTERFACE = "org.magcald.Magnetometer1"
PATH = "/org/magcald/Magnetometer1"


def connect(bus):
    if bus == "system":
        return Gio.bus_get_sync(Gio.BusType.SYSTEM, None)
    if bus == "session":
        return Gio.bus_get_sync(Gio.BusType.SESSION, None)
    flags = (Gio.DBusConnectionFlags.AUTHENTICATION_CLIENT
             | Gio.DBusConnectionFlags.MESSAGE_BUS_CONNECTION)
    return Gio.DBusConnection.new_for_address_sync(bus, flags, None, None)


def describe(bus):
    return f"{bus} bus" if bus in ("system", "session") else f"bus {bus}"


def value(proxy, name):
    variant = proxy.get_cached_property(name)
    return None if variant is None else variant.unpack()


def show(proxy):
    heading = value(proxy, "Heading")
    true_heading = value(proxy, "TrueHeading")
    state = value(proxy, "State") or "unknown"
    if heading is None or math.isnan(heading):
        detail = value(proxy, "StateDetail") or value(proxy, "TiltDetail") or ""
        print(f"no heading ({state}{': ' + detail if detail else ''})", flush=True)
    elif true_heading is None or math.isnan(true_heading):
        print(f"heading {heading:.2f} magnetic ({state})", flush=True)
    else:
        print(f"heading {heading:.2f} magnetic, {true_heading:.2f} true ({state})", flush=True)


def main():
    bus = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("MAGCALD_BUS", "system")
    try:
        connection = connect(bus)
        proxy = Gio.DBusProxy.new_sync(connection, Gio.DBusProxyFlags.DO_NOT_AUTO_START, None, NAME, PATH,
                                       INTERFACE, None)
    except GLib.Error as error:
        sys.exit(f"heading.py: cannot reach the {describe(bus)}: {error.message}")
    if proxy.get_name_owner() is None:
        sys.exit(f"heading.py: magcald is not running on the {describe(bus)} (no owner of {NAME})")

    def on_changed(proxy, changed, invalidated):
        if "Heading" in changed.keys() or "State" in changed.keys():
            show(proxy)

    def on_owner(proxy, _spec):
        if proxy.get_name_owner() is None:
            print("magcald left the bus: waiting for it", file=sys.stderr, flush=True)
        else:
            show(proxy)

    proxy.connect("g-properties-changed", on_changed)
    proxy.connect("notify::g-name-owner", on_owner)
    show(proxy)
    loop = GLib.MainLoop()
    GLib.unix_signal_add(GLib.PRIORITY_DEFAULT, signal.SIGINT, loop.quit)
    GLib.unix_signal_add(GLib.PRIORITY_DEFAULT, signal.SIGTERM, loop.quit)
    loop.run()


if __name__ == "__main__":
    main()
