# SPDX-License-Identifier: GPL-3.0-or-later
# The man pages magcald(8) and magcald.conf(5): scdoc sources here, turned into roff and
# gzipped (-9n: no name or time stamp in the header, as Debian wants) at build time, part of
# `all`, installed under ${CMAKE_INSTALL_MANDIR}. Without scdoc they are skipped with a
# message, unless MAGCALD_REQUIRE_MAN_PAGES is on (tools/package.sh: a package must have them).
option(MAGCALD_REQUIRE_MAN_PAGES "Fail the configure when scdoc (Debian package scdoc) is missing" OFF)
find_program(SCDOC_EXECUTABLE scdoc)
find_program(GZIP_EXECUTABLE gzip)
if(NOT SCDOC_EXECUTABLE OR NOT GZIP_EXECUTABLE)
  if(MAGCALD_REQUIRE_MAN_PAGES)
    message(FATAL_ERROR "magcald: the man pages need scdoc and gzip (apt-get install scdoc gzip; tools/deps.sh installs them)")
  endif()
  message(STATUS "magcald: scdoc not found: the man pages are not built (apt-get install scdoc)")
  return()
endif()

set(MAGCALD_MAN_PAGES magcald.8 magcald.conf.5)
set(outputs)
foreach(page IN LISTS MAGCALD_MAN_PAGES)
  string(REGEX MATCH "[0-9]$" section "${page}")
  set(source ${CMAKE_CURRENT_SOURCE_DIR}/${page}.scd)
  set(output ${CMAKE_CURRENT_BINARY_DIR}/${page}.gz)
  # scdoc dates the page from SOURCE_DATE_EPOCH when it is set (reproducible builds).
  add_custom_command(
    OUTPUT ${output}
    COMMAND sh -c "\"$1\" < \"$2\" > \"$4.tmp\" && \"$3\" -9n -c \"$4.tmp\" > \"$4.gz.tmp\" && rm -f \"$4.tmp\" && mv -f \"$4.gz.tmp\" \"$4.gz\""
            sh ${SCDOC_EXECUTABLE} ${source} ${GZIP_EXECUTABLE} ${CMAKE_CURRENT_BINARY_DIR}/${page}
    DEPENDS ${source}
    COMMENT "Generating the man page ${page} (scdoc)"
    VERBATIM)
  list(APPEND outputs ${output})
  install(FILES ${output} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
endforeach()
add_custom_target(magcald_man_pages ALL DEPENDS ${outputs})
