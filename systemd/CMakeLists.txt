# SPDX-License-Identifier: GPL-3.0-or-later
# Installed system integration: the unit, the sysusers entry, the D-Bus policy, the
# introspection XML (generated from the daemon's vtable at build time) and the sample config.

# Configure with -DCMAKE_INSTALL_PREFIX=/usr for a system install: then the unit goes to
# /usr/lib/systemd/system, the policy to /usr/share/dbus-1/system.d and the config to
# /etc/magcald (GNUInstallDirs maps the sysconfdir of prefix /usr to /etc).
set(MAGCALD_UNIT_DIR "lib/systemd/system" CACHE STRING "Where magcald.service goes (relative: under the prefix)")
set(MAGCALD_SYSUSERS_DIR "lib/sysusers.d" CACHE STRING "Where the sysusers entry goes")
set(MAGCALD_DBUS_DIR "${CMAKE_INSTALL_DATAROOTDIR}/dbus-1" CACHE STRING "dbus-1 data directory")

# The unit names /usr/bin/magcald; with another prefix, install a copy that names ours.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/magcald.service MAGCALD_UNIT_TEXT)
string(REPLACE "/usr/bin/magcald" "${CMAKE_INSTALL_FULL_BINDIR}/magcald" MAGCALD_UNIT_TEXT "${MAGCALD_UNIT_TEXT}")
string(REPLACE "/etc/magcald/" "${CMAKE_INSTALL_FULL_SYSCONFDIR}/magcald/" MAGCALD_UNIT_TEXT "${MAGCALD_UNIT_TEXT}")
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/magcald.service CONTENT "${MAGCALD_UNIT_TEXT}" @ONLY)

# The XML cannot drift from the code: it is what the binary's own vtable introspects to.
set(MAGCALD_INTERFACE_XML ${CMAKE_CURRENT_BINARY_DIR}/org.magcald.Magnetometer1.xml)
add_custom_command(
  OUTPUT ${MAGCALD_INTERFACE_XML}
  COMMAND magcald introspect > ${MAGCALD_INTERFACE_XML}.tmp
  COMMAND ${CMAKE_COMMAND} -E rename ${MAGCALD_INTERFACE_XML}.tmp ${MAGCALD_INTERFACE_XML}
  DEPENDS magcald
  COMMENT "Generating the D-Bus introspection XML from the magcald vtable"
  VERBATIM)
add_custom_target(magcald_interface_xml ALL DEPENDS ${MAGCALD_INTERFACE_XML})

install(FILES ${CMAKE_CURRENT_BINARY_DIR}/magcald.service DESTINATION ${MAGCALD_UNIT_DIR})
install(FILES magcald.sysusers DESTINATION ${MAGCALD_SYSUSERS_DIR} RENAME magcald.conf)
install(FILES org.magcald.Magnetometer1.conf DESTINATION ${MAGCALD_DBUS_DIR}/system.d)
# net.hadess.SensorProxy for [Compat] SensorProxy=yes (docs/integrations.md): not named like
# the iio-sensor-proxy package's own net.hadess.SensorProxy.conf, which may be installed too.
install(FILES magcald-sensorproxy.conf DESTINATION ${MAGCALD_DBUS_DIR}/system.d)
install(FILES ${MAGCALD_INTERFACE_XML} DESTINATION ${MAGCALD_DBUS_DIR}/interfaces)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/../conf/magcald.conf DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/magcald)
# The drop-in that gives the [Nmea] output the network back, for the user to copy (never on by default).
install(FILES magcald-nmea.conf DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
