# SPDX-License-Identifier: GPL-3.0-or-later
# The bash completion, installed where bash-completion loads it on demand: its pkg-config
# completionsdir, with our datadir (/usr/share/bash-completion/completions for prefix /usr),
# else that path under our datadir.
set(MAGCALD_BASH_COMPLETION_DIR "" CACHE STRING "Where the bash completion goes (empty: bash-completion's completionsdir for our datadir)")
if(NOT MAGCALD_BASH_COMPLETION_DIR)
  set(MAGCALD_BASH_COMPLETION_DIR ${CMAKE_INSTALL_FULL_DATADIR}/bash-completion/completions)
  if(PKG_CONFIG_EXECUTABLE)
    execute_process(
      COMMAND ${PKG_CONFIG_EXECUTABLE} --define-variable=datadir=${CMAKE_INSTALL_FULL_DATADIR}
              --variable=completionsdir bash-completion
      OUTPUT_VARIABLE completionsdir OUTPUT_STRIP_TRAILING_WHITESPACE
      RESULT_VARIABLE found ERROR_QUIET)
    if(found EQUAL 0 AND completionsdir)
      set(MAGCALD_BASH_COMPLETION_DIR ${completionsdir})
    endif()
  endif()
endif()
install(FILES magcald DESTINATION ${MAGCALD_BASH_COMPLETION_DIR})
