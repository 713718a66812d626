# CubexrPackaging — what `cmake --install` and the Debian package carry besides the layer itself
# (driver/ installs the library to <libdir>/cubexr and writes its manifest to
# <datadir>/openxr/1/api_layers/implicit.d), and the CPack DEB configuration.
#
#   <datadir>/cubexr/install.sh        installer/install.sh: run from here it needs no build
#                                      directory (`install.sh --user` copies the layer into the
#                                      user's XDG folders)
#   <datadir>/cubexr/<layer>.json.in   the manifest template install.sh fills
#   <datadir>/cubexr/config-default.json  the documented default configuration
#   <bindir>/cubexr                    the command line (component `cli`)
#
# The package: cpack --config <build>/CPackConfig.cmake -G DEB
# installs to /usr, so the manifest lands in /usr/share/openxr/1/api_layers/implicit.d (a folder of
# the loader's default XDG_DATA_DIRS). The library goes to /usr/<libdir>/cubexr with the libdir the
# build was configured with: configure with -DCMAKE_INSTALL_PREFIX=/usr for Debian's multiarch
# /usr/lib/<triplet>/cubexr (GNUInstallDirs picks it only for that prefix).
include(GNUInstallDirs)

set(CUBEXR_SHARE_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/cubexr)
install(PROGRAMS ${CUBEXR_ROOT}/installer/install.sh DESTINATION ${CUBEXR_SHARE_INSTALL_DIR})
install(FILES ${CUBEXR_ROOT}/manifest/XR_APILAYER_CUBEXR_instrumented_cube.json.in
        DESTINATION ${CUBEXR_SHARE_INSTALL_DIR})
if(WIN32)
  install(FILES ${CUBEXR_ROOT}/installer/windows/install.ps1 DESTINATION ${CUBEXR_SHARE_INSTALL_DIR})
endif()
# OPTIONAL: checked at install time, so a tree configured before the default existed still
# installs (install.sh then says there is no default configuration).
install(FILES ${CUBEXR_ROOT}/manifest/config-default.json
        DESTINATION ${CUBEXR_SHARE_INSTALL_DIR} OPTIONAL)

if(TARGET cubexr)
  # A component of its own, so that `cmake --install <build> --component Unspecified` installs the
  # layer and its installer without needing the command line built.
  install(TARGETS cubexr RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)
endif()

# ---- Debian package ----------------------------------------------------------------------------
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME cubexr)
set(CPACK_PACKAGE_VENDOR "cubexr")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "instrumented cube (IMU, camera markers, grip force) as a tracked OpenXR controller")
set(CPACK_PACKAGE_CONTACT "cubexr maintainers <cubexr@localhost>")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "cubexr maintainers <cubexr@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "instrumented cube (IMU, camera markers, grip force) as a tracked OpenXR controller
 The OpenXR API layer XR_APILAYER_CUBEXR_instrumented_cube, registered as an implicit layer
 (loaded while CUBEXR_LAYER_ENABLE=1 is set, never while CUBEXR_LAYER_DISABLE=1 is), and the
 cubexr command line (simulated cube, camera tools, calibration, demo).")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
# Stage through DESTDIR with the prefix /usr: the manifest driver/ writes at install time then
# names the library by its final path (/usr/...), not by CPack's staging folder (which it would
# with CPack's default of installing into <staging>/usr as the prefix).
set(CPACK_SET_DESTDIR ON)
set(CPACK_INSTALL_PREFIX /usr)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
# An application needs the loader to reach the layer; the layer itself does not link it.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "libopenxr-loader1")
find_program(CUBEXR_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(CUBEXR_DPKG_SHLIBDEPS)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
else()
  # Debian 12's runtime packages of what the layer links (spdlog, fmt, the C++ runtime); without
  # dpkg-shlibdeps the command line's own libraries (OpenCV, jsoncpp, AprilTag) are not listed.
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "libspdlog1.10, libfmt9, libstdc++6 (>= 12), libgcc-s1, libc6 (>= 2.36)")
endif()

if(CMAKE_LIBRARY_ARCHITECTURE AND NOT CMAKE_INSTALL_LIBDIR MATCHES "${CMAKE_LIBRARY_ARCHITECTURE}")
  message(STATUS "cubexr: the .deb puts the layer in /usr/${CMAKE_INSTALL_LIBDIR}/cubexr; configure "
                 "with -DCMAKE_INSTALL_PREFIX=/usr for /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cubexr")
endif()

include(CPack)
