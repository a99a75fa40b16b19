# The C firmware example cross-built with plain CMake for a Cortex-M4F board
# (QEMU's mps2-an386: startup code and linker script in ../mcu) against the
# installed thumbv7em-none-eabihf comanip package:
#   cargo xtask capi-package
#   cmake -S examples/c/cmake-mcu -B build-mcu \
#     -DCMAKE_TOOLCHAIN_FILE=$PWD/examples/c/cmake-mcu/arm-none-eabi.cmake \
#     -DCMAKE_PREFIX_PATH=$PWD/target/capi/package/thumbv7em-none-eabihf
#   cmake --build build-mcu
#   qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
#     -semihosting-config enable=on,target=native -kernel build-mcu/comanip_mcu.elf
# (`cargo xtask test capi` does exactly this and compares the output with the gcc
# build's.) For a real board, replace the linker script's memory map and the
# board_* stand-ins (-DCOMANIP_BOARD_EXTERNAL).
cmake_minimum_required(VERSION 3.13)
project(comanip_mcu_example C)
find_package(comanip 0.1 CONFIG REQUIRED)
set(MCU ${CMAKE_CURRENT_SOURCE_DIR}/../mcu)
add_executable(comanip_mcu.elf ../firmware_main.c ${MCU}/startup.c)
set_target_properties(comanip_mcu.elf PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_options(comanip_mcu.elf PRIVATE
    -T${MCU}/mps2-an386.ld --specs=rdimon.specs -nostartfiles -Wl,--gc-sections)
target_link_libraries(comanip_mcu.elf PRIVATE comanip::comanip)
