# SPDX-License-Identifier: GPL-3.0-or-later
# The Debian package (CPack DEB): `cpack -G DEB` in a build configured with
# -DCMAKE_INSTALL_PREFIX=/usr (tools/package.sh does both). The package holds what
# `cmake --install` installs (binary, unit, sysusers entry, bus policy, interface XML, sample
# config, WMM file) plus the maintainer scripts in packaging/debian/.
#
# The prefix is compiled into the binary (where it finds its config and the WMM file), so a
# package is only right for the prefix it was configured with; it installs under that prefix.
if(NOT CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  message(STATUS "magcald: CMAKE_INSTALL_PREFIX is ${CMAKE_INSTALL_PREFIX}; a Debian package needs /usr (tools/package.sh sets it)")
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME magcald)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "magcald maintainers <magcald@users.noreply.github.com>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "calibrated HMC5883L compass daemon on D-Bus")
# The long description; CPack puts the summary above it as the synopsis line.
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
  "magcald polls an HMC5883L-class magnetometer on /dev/i2c-N, applies a six-face\n\
calibration and publishes the corrected field, heading and true heading (World\n\
Magnetic Model declination) as org.magcald.Magnetometer1 on the system bus. It\n\
includes the interactive calibration procedure and offline fit tools.")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
# magcald_<version>_<arch>.deb
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_STRIP_FILES ON)

# The libraries' packages from the binary itself (dpkg-shlibdeps); what the scripts run on
# top: systemd-sysusers (systemd), deb-systemd-helper/-invoke (init-system-helpers), the
# system bus the daemon publishes on (dbus).
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd, dbus, init-system-helpers (>= 1.52)")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "i2c-tools")

# A cross build names the target architecture (dpkg would answer the build machine's).
if(CMAKE_CROSSCOMPILING AND MAGCALD_DEB_ARCHITECTURE)
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${MAGCALD_DEB_ARCHITECTURE})
endif()

set(MAGCALD_DEB_SCRIPTS ${PROJECT_SOURCE_DIR}/packaging/debian)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${MAGCALD_DEB_SCRIPTS}/postinst ${MAGCALD_DEB_SCRIPTS}/prerm ${MAGCALD_DEB_SCRIPTS}/postrm
  ${MAGCALD_DEB_SCRIPTS}/conffiles)
# Scripts 0755 and conffiles 0644 in the package, whatever the checkout's modes.
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)

include(CPack)
