# The Debian package (cmake/CubexrPackaging.cmake): cpack -G DEB from this build, then its contents
# as dpkg sees them: the layer under /usr/<libdir>/cubexr, the manifest in the loader's
# /usr/share/openxr/1/api_layers/implicit.d naming that library by its final path (not CPack's
# staging folder), the installer with its template, the command line, and shared-library Depends.
#
#   cmake -DBUILD_DIR=... -DWORK_DIR=... -DLIBDIR=... -DREQUIRED_FILES=a|b -P deb_package_test.cmake
#
# Prints "SKIPPED: ..." (the test's SKIP_REGULAR_EXPRESSION) without dpkg-deb, or when a file the
# package carries is not built yet (cpack packs what is built; it does not build).
foreach(var BUILD_DIR WORK_DIR LIBDIR REQUIRED_FILES)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "deb_package_test.cmake: -D${var}=... is required")
  endif()
endforeach()

find_program(DPKG_DEB dpkg-deb)
if(NOT DPKG_DEB)
  message("SKIPPED: no dpkg-deb")
  return()
endif()
string(REPLACE "|" ";" REQUIRED_FILES "${REQUIRED_FILES}")
foreach(file IN LISTS REQUIRED_FILES)
  if(NOT EXISTS "${file}")
    message("SKIPPED: ${file} is not built (build everything first: cmake --build <build dir>)")
    return()
  endif()
endforeach()

file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
get_filename_component(cmake_bin_dir "${CMAKE_COMMAND}" DIRECTORY)
execute_process(
  COMMAND "${cmake_bin_dir}/cpack" --config "${BUILD_DIR}/CPackConfig.cmake" -G DEB -B "${WORK_DIR}"
  RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "cpack failed (${status}):\n${out}")
endif()
file(GLOB packages "${WORK_DIR}/cubexr_*.deb")
list(LENGTH packages count)
if(NOT count EQUAL 1)
  message(FATAL_ERROR "expected one cubexr_*.deb in ${WORK_DIR}, found: ${packages}\n${out}")
endif()
list(GET packages 0 package)
message(STATUS "package: ${package}")

execute_process(COMMAND "${DPKG_DEB}" -c "${package}" RESULT_VARIABLE status OUTPUT_VARIABLE listing)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "dpkg-deb -c failed")
endif()
message(STATUS "contents:\n${listing}")
set(layer_manifest usr/share/openxr/1/api_layers/implicit.d/XR_APILAYER_CUBEXR_instrumented_cube.json)
set(layer_library usr/${LIBDIR}/cubexr/libXR_APILAYER_CUBEXR_instrumented_cube.so)
foreach(expected
    ${layer_manifest} ${layer_library}
    usr/share/cubexr/install.sh usr/share/cubexr/XR_APILAYER_CUBEXR_instrumented_cube.json.in
    usr/bin/cubexr)
  string(FIND "${listing}" "./${expected}\n" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "the package lacks /${expected}")
  endif()
endforeach()

set(root "${WORK_DIR}/root")
execute_process(COMMAND "${DPKG_DEB}" -x "${package}" "${root}" RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "dpkg-deb -x failed")
endif()
file(READ "${root}/${layer_manifest}" manifest)
string(FIND "${manifest}" "\"library_path\": \"/${layer_library}\"" at)
if(at EQUAL -1)
  message(FATAL_ERROR "the packaged manifest does not name /${layer_library}:\n${manifest}")
endif()

execute_process(COMMAND "${DPKG_DEB}" -f "${package}" Depends OUTPUT_VARIABLE depends)
message(STATUS "Depends: ${depends}")
foreach(dependency libc6 libstdc\\+\\+6 libspdlog)
  if(NOT depends MATCHES "${dependency}")
    message(FATAL_ERROR "Depends lacks ${dependency}: ${depends}")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK_DIR}")
message(STATUS "the Debian package is complete")
