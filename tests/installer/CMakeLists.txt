# tests/installer — installer/install.sh through the real Khronos loader over the headless test
# runtime (tests/runtime), in a temporary home; and shellcheck on the script when it is installed.
#
#   cubexr_installer_test  install --user from this build directory, from a `cmake --install`
#                          tree (--user and --system --prefix), uninstall, the configuration,
#                          --dry-run, bad usage (SERIAL: it loads the layer into the loader)
#   InstallerShellcheck    shellcheck installer/install.sh
#   InstallerDebPackage    cpack -G DEB from this build and the package's contents (about 10 s;
#                          skipped until everything it packs is built)
find_program(CUBEXR_SHELLCHECK shellcheck)
if(CUBEXR_SHELLCHECK)
  add_test(NAME InstallerShellcheck
           COMMAND ${CUBEXR_SHELLCHECK} ${CUBEXR_ROOT}/installer/install.sh)
  set_tests_properties(InstallerShellcheck PROPERTIES LABELS unit)
endif()

# Every file the package carries (the targets with install rules): cpack packs, it does not build.
set(cubexr_packaged_files "$<TARGET_FILE:cubexr_layer>")
foreach(packaged_target cubexr cubexr-probe)
  if(TARGET ${packaged_target})
    string(APPEND cubexr_packaged_files "|$<TARGET_FILE:${packaged_target}>")
  endif()
endforeach()
add_test(NAME InstallerDebPackage
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/deb_package -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
          -DREQUIRED_FILES=${cubexr_packaged_files}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/deb_package_test.cmake)
# "packaging": cpack and dpkg on the built files; nothing of ours runs, so the sanitizer presets
# leave it out.
set_tests_properties(InstallerDebPackage PROPERTIES
  LABELS "integration;packaging" SKIP_REGULAR_EXPRESSION "SKIPPED:" TIMEOUT 120)

if(NOT CUBEXR_TEST_RUNTIME_MANIFEST)
  # tests/runtime sets it; without a runtime the loader cannot create an instance.
  message(WARNING "tests/installer: no test runtime (CUBEXR_TEST_RUNTIME_MANIFEST): "
                  "cubexr_installer_test is not built")
  return()
endif()


cubexr_add_test(cubexr_installer_test SERIAL
  SOURCES installer_test.cpp
  LIBS cubexr_openxr_loader
  LABELS integration)
target_include_directories(cubexr_installer_test PRIVATE ${CUBEXR_ROOT})
target_compile_definitions(cubexr_installer_test PRIVATE
  CUBEXR_INSTALL_SCRIPT="${CUBEXR_ROOT}/installer/install.sh"
  CUBEXR_SOURCE_DIR="${CUBEXR_ROOT}"
  CUBEXR_BUILD_DIR="${CMAKE_BINARY_DIR}"
  CUBEXR_CMAKE_COMMAND="${CMAKE_COMMAND}"
  CUBEXR_TEST_RUNTIME_MANIFEST="${CUBEXR_TEST_RUNTIME_MANIFEST}")
# What install.sh and `cmake --install --component Unspecified` take from this build: every
# target with an install rule in the default component must be built (the `cubexr` command line
# is in component cli, so it need not be).
add_dependencies(cubexr_installer_test cubexr_layer cubexr_test_runtime)
foreach(installed_target cubexr-probe)
  if(TARGET ${installed_target})
    add_dependencies(cubexr_installer_test ${installed_target})
  endif()
endforeach()
