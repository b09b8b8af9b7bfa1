# SPDX-License-Identifier: GPL-3.0-or-later
# What Debian wants in /usr/share/doc/magcald: the machine-readable copyright file (DEP-5) and
# the changelog, gzipped -9n. magcald is a native package (no Debian revision), so its changelog
# is changelog.gz (changelog.Debian.gz is for a Debian revision of an upstream's release), and
# the lintian overrides, each with its reason.

# The changelog's newest entry is the version being built: dpkg and lintian compare them.
file(STRINGS changelog MAGCALD_CHANGELOG_TOP LIMIT_COUNT 1)
if(NOT MAGCALD_CHANGELOG_TOP MATCHES "^magcald \\(${PROJECT_VERSION}\\) ")
  message(FATAL_ERROR "packaging/debian/changelog starts with '${MAGCALD_CHANGELOG_TOP}', but the project is version "
                      "${PROJECT_VERSION}: add an entry for it at the top")
endif()
find_program(GZIP_EXECUTABLE gzip REQUIRED)
set(MAGCALD_CHANGELOG_GZ ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz)
add_custom_command(
  OUTPUT ${MAGCALD_CHANGELOG_GZ}
  COMMAND sh -c "\"$1\" -9n -c \"$2\" > \"$3.tmp\" && mv -f \"$3.tmp\" \"$3\""
          sh ${GZIP_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/changelog ${MAGCALD_CHANGELOG_GZ}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/changelog
  COMMENT "Compressing the Debian changelog (gzip -9n)"
  VERBATIM)
add_custom_target(magcald_changelog ALL DEPENDS ${MAGCALD_CHANGELOG_GZ})

install(FILES copyright ${MAGCALD_CHANGELOG_GZ} DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES lintian-overrides DESTINATION ${CMAKE_INSTALL_DATADIR}/lintian/overrides RENAME magcald)
