# Bare-metal Cortex-M4F (ARMv7E-M, single-precision FPU, hard-float ABI), Arm GNU toolchain from Debian
# (gcc-arm-none-eabi, libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-newlib), newlib-nano.
# Builds the fixed-point core only (configure with -DDRIFTWATCH_BARE_METAL=ON: core/ folders with a
# HOSTED_ONLY file are left out) and the example image in firmware/baremetal. Usage: cmake --preset cortex-m4.
#
# Notes (docs/toolchains.md):
#  - No startup code or linker script exists at compiler-check time: try_compile builds static libraries.
#  - -fno-exceptions -fno-rtti -fno-threadsafe-statics: no unwinder, no typeinfo, no __cxa_guard_*.
#  - nano.specs selects libc_nano/libstdc++_nano from thumb/v7e-m+fp/hard; nosys.specs supplies stub
#    syscalls. The image check in firmware/baremetal fails the build if malloc/free/new/__cxa_* get linked.
#  - int32_t is `long` here (not `int` as on Linux): printf formats and overloads differ; no __int128.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR cortex-m4)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(_dw_cpu_flags "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
set(CMAKE_C_FLAGS_INIT "${_dw_cpu_flags} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT
    "${_dw_cpu_flags} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
set(CMAKE_ASM_FLAGS_INIT "${_dw_cpu_flags}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_dw_cpu_flags} -specs=nano.specs -specs=nosys.specs -Wl,--gc-sections")

# Target tools for the image checks and size report.
find_program(DRIFTWATCH_NM arm-none-eabi-nm REQUIRED)
find_program(DRIFTWATCH_SIZE arm-none-eabi-size REQUIRED)
find_program(DRIFTWATCH_OBJDUMP arm-none-eabi-objdump)
# Runs the images on an emulated Cortex-M4 board (Debian qemu-system-arm), for the bare-metal tests.
find_program(DRIFTWATCH_QEMU_SYSTEM_ARM qemu-system-arm)

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_FIND_ROOT_PATH /usr/lib/arm-none-eabi)
