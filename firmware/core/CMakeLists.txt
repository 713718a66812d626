# The freestanding firmware core: built once for the host (linked by the simulator, the host
# protocol code and the tests) and once for the ESP8266 by the `firmware-xtensa` target.
set(CUBEXR_FW_CORE_SOURCES
  wire.cpp
  session.cpp
  packetizer.cpp
  mpu9250.cpp
  fsr_mux.cpp
  on_device_calibration.cpp
  firmware.cpp
)
list(TRANSFORM CUBEXR_FW_CORE_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)

set(CUBEXR_FW_FLAGS -fno-exceptions -fno-rtti -fno-threadsafe-statics)

add_library(cubexr_fw_core STATIC ${CUBEXR_FW_CORE_SOURCES})
target_include_directories(cubexr_fw_core PUBLIC ${CUBEXR_ROOT})
set_target_properties(cubexr_fw_core PROPERTIES CXX_STANDARD 17)
target_compile_options(cubexr_fw_core PRIVATE ${CUBEXR_FW_FLAGS})
cubexr_warnings(cubexr_fw_core)

# Cross-compile the same sources with Debian's gcc-xtensa-lx106 + picolibc and print the size
# (through ccache when the host compiles through it). The sanitizer builds leave it out: they test
# host code only.
option(CUBEXR_FIRMWARE_CROSS "Cross-compile the firmware core for the ESP8266 (firmware-xtensa)" ON)
find_program(XTENSA_CXX xtensa-lx106-elf-g++)
find_program(XTENSA_SIZE xtensa-lx106-elf-size)
set(CUBEXR_PICOLIBC_SPECS /usr/lib/xtensa-lx106-elf/picolibc.specs)
if(CUBEXR_FIRMWARE_CROSS AND XTENSA_CXX AND XTENSA_SIZE)
  set(xtensa_dir ${CMAKE_BINARY_DIR}/firmware-xtensa)
  set(xtensa_objects)
  foreach(src IN LISTS CUBEXR_FW_CORE_SOURCES)
    get_filename_component(stem ${src} NAME_WE)
    set(obj ${xtensa_dir}/${stem}.o)
    add_custom_command(
      OUTPUT ${obj}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${xtensa_dir}
      COMMAND ${CMAKE_CXX_COMPILER_LAUNCHER} ${XTENSA_CXX} -std=c++17 -Os -ffreestanding ${CUBEXR_FW_FLAGS}
              -ffunction-sections -fdata-sections -mlongcalls -mtext-section-literals
              -Wall -Wextra -Wpedantic -Werror
              --specs=${CUBEXR_PICOLIBC_SPECS} -I${CUBEXR_ROOT} -MMD -MF ${obj}.d -c ${src} -o ${obj}
      DEPENDS ${src}
      DEPFILE ${obj}.d
      COMMENT "xtensa-lx106: ${stem}.cpp"
      VERBATIM)
    list(APPEND xtensa_objects ${obj})
  endforeach()
  set(xtensa_lib ${xtensa_dir}/firmware_core.o)
  add_custom_command(
    OUTPUT ${xtensa_lib}
    COMMAND ${XTENSA_CXX} -r -nostdlib -o ${xtensa_lib} ${xtensa_objects}
    DEPENDS ${xtensa_objects}
    COMMENT "xtensa-lx106: linking the firmware core"
    VERBATIM)
  add_custom_target(firmware-xtensa ALL
    COMMAND ${XTENSA_SIZE} -t ${xtensa_objects} ${xtensa_lib}
    DEPENDS ${xtensa_lib}
    COMMENT "Firmware core object size (text = flash code, data + bss = RAM):"
    VERBATIM)
elseif(CUBEXR_FIRMWARE_CROSS)
  message(STATUS "xtensa-lx106-elf-g++ not found: the firmware-xtensa target is not available")
endif()
