# ccache, when installed, in front of the C and C++ compilers (CI installs it: installer/deps-debian.sh).
#
# A clone in another folder (CI's fresh clone) hits the cache of the last build because
#  - ccache hashes paths relative to CCACHE_BASEDIR, which is set to the source tree, and
#  - -ffile-prefix-map rewrites the source tree's absolute path to "." in __FILE__, debug info and
#    coverage data, so the cached objects do not name the folder they were built in (hash_dir off).
# The sloppiness lets precompiled headers (cmake/CubexrPrecompiledHeaders.cmake) be cached.
# CUBEXR_CCACHE=OFF turns it off; an explicit CMAKE_<LANG>_COMPILER_LAUNCHER wins.
option(CUBEXR_CCACHE "Compile through ccache when it is installed" ON)

find_program(CUBEXR_CCACHE_PROGRAM ccache)
if(CUBEXR_CCACHE AND CUBEXR_CCACHE_PROGRAM)
  set(launcher ${CMAKE_COMMAND} -E env
      CCACHE_BASEDIR=${CMAKE_SOURCE_DIR}
      CCACHE_NOHASHDIR=1
      CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
      ${CUBEXR_CCACHE_PROGRAM})
  foreach(lang C CXX)
    if(NOT CMAKE_${lang}_COMPILER_LAUNCHER)
      set(CMAKE_${lang}_COMPILER_LAUNCHER ${launcher})
    endif()
  endforeach()
  add_compile_options(-ffile-prefix-map=${CMAKE_SOURCE_DIR}/=)
  message(STATUS "cubexr: compiling through ${CUBEXR_CCACHE_PROGRAM}")
endif()
