# CMake toolchain file: GNU Arm Embedded (arm-none-eabi-gcc) for a Cortex-M4F with
# its single-precision FPU, hard-float ABI — the ABI of the thumbv7em-none-eabihf
# comanip package.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_C_FLAGS_INIT "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2")
# No host executable can be linked without the board's start-up code.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
