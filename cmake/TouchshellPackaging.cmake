# Installing and packaging: `cmake --install` lays out the appliance, CPack makes a Debian
# package of it (for the architecture it is built on: amd64 here, arm64 on an arm64 host or
# in the cross build of toolchain/cross-aarch64.sh).
#
#   /usr/bin/touchshelld, /usr/bin/touchshell
#   /usr/share/touchshell/web          the panel
#   /usr/share/touchshell/boards       the shipped boards (sim and its shells)
#   /usr/share/touchshell/cases        the shipped case library
#   /etc/touchshell/board.json         the board the unit runs: the sim board, its store in
#                                      /var/lib/touchshell (the unit's StateDirectory)
#   /lib/systemd/system/touchshelld.service
#   /usr/share/doc/touchshell          README, the API and the appliance's docs
include(GNUInstallDirs)

install(TARGETS touchshelld touchshell RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY "${PROJECT_SOURCE_DIR}/web/" DESTINATION ${CMAKE_INSTALL_DATADIR}/touchshell/web
        FILES_MATCHING PATTERN "*.html" PATTERN "*.js" PATTERN "*.css" PATTERN "*.svg" PATTERN "*.png")
install(DIRECTORY "${PROJECT_SOURCE_DIR}/board/" DESTINATION ${CMAKE_INSTALL_DATADIR}/touchshell/boards)
install(DIRECTORY "${PROJECT_SOURCE_DIR}/cases/" DESTINATION ${CMAKE_INSTALL_DATADIR}/touchshell/cases FILES_MATCHING PATTERN "*.json")

# The installed board: the sim board with its store where systemd's StateDirectory is.
file(READ "${PROJECT_SOURCE_DIR}/board/sim/board.json" _touchshell_board)
# The patient's WAV files too: under ProtectSystem=strict only the StateDirectory is writable.
string(REPLACE "\"directory\": \"../../var/sim\"" "\"directory\": \"/var/lib/touchshell\"" _touchshell_installed_board "${_touchshell_board}")
string(REPLACE "\"device\": \"../../var/sim/audio\"" "\"device\": \"/var/lib/touchshell/audio\"" _touchshell_installed_board "${_touchshell_installed_board}")
if(NOT _touchshell_installed_board MATCHES "/var/lib/touchshell\"" OR NOT _touchshell_installed_board MATCHES "/var/lib/touchshell/audio\"")
  message(FATAL_ERROR "packaging: board/sim/board.json's storage.directory or audio.device is not under ../../var/sim any more; update cmake/TouchshellPackaging.cmake")
endif()
file(WRITE "${PROJECT_BINARY_DIR}/installed/board.json" "${_touchshell_installed_board}")
install(FILES "${PROJECT_BINARY_DIR}/installed/board.json" DESTINATION /etc/touchshell)
install(FILES "${PROJECT_SOURCE_DIR}/systemd/touchshelld.service" DESTINATION /lib/systemd/system)
install(FILES "${PROJECT_SOURCE_DIR}/systemd/touchshell-sysusers.conf" DESTINATION /usr/lib/sysusers.d RENAME touchshell.conf)
install(FILES "${PROJECT_SOURCE_DIR}/systemd/60-touchshell-gpio.rules" DESTINATION /lib/udev/rules.d)
install(FILES "${PROJECT_SOURCE_DIR}/README.md" "${PROJECT_SOURCE_DIR}/docs/api.md" "${PROJECT_SOURCE_DIR}/docs/appliance.md"
        DESTINATION ${CMAKE_INSTALL_DOCDIR})

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME touchshell)
set(CPACK_PACKAGE_VENDOR "touchshell")
set(CPACK_PACKAGE_CONTACT "touchshell developers <touchshell@example.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}: the appliance daemon, its tool and its web panel")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # the libraries' packages, from dpkg-shlibdeps
if(TOUCHSHELL_DEBIAN_ARCHITECTURE)
  # A cross build (toolchain/aarch64.cmake): the package is for the target, and
  # dpkg-shlibdeps looks at the sysroot's libraries (-l), with the target's objdump
  # (DEB_HOST_ARCH), in the package database that toolchain/cross-aarch64.sh wrote beside
  # the sysroot (DPKG_ADMINDIR, read by the dpkg-query that dpkg-shlibdeps runs).
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${TOUCHSHELL_DEBIAN_ARCHITECTURE})
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS
      "${CMAKE_SYSROOT}/lib/${CMAKE_LIBRARY_ARCHITECTURE}" "${CMAKE_SYSROOT}/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}")
  file(WRITE "${PROJECT_BINARY_DIR}/cpack-cross.cmake"
       "set(ENV{DEB_HOST_ARCH} ${TOUCHSHELL_DEBIAN_ARCHITECTURE})\n"
       "set(ENV{DPKG_ADMINDIR} \"${TOUCHSHELL_SHLIBDEPS_ADMINDIR}\")\n")
  set(CPACK_PROJECT_CONFIG_FILE "${PROJECT_BINARY_DIR}/cpack-cross.cmake")
endif()
# Speech and rendering load these at run time, not through the linker.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "espeak-ng-data, libegl-mesa0, libgl1-mesa-dri, systemd")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA "${PROJECT_SOURCE_DIR}/systemd/debian/postinst;${PROJECT_SOURCE_DIR}/systemd/debian/prerm;${PROJECT_SOURCE_DIR}/systemd/debian/conffiles")
include(CPack)
