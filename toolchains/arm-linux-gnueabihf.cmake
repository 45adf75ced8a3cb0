# 32-bit ARM Linux, hard float (armhf: ARMv7-A, Thumb-2, VFPv3-D16), Debian cross compiler
# g++-arm-linux-gnueabihf; tests run under qemu-arm. No __int128 here: the core takes the portable
# two-word 128-bit path (core/fixed/wide_int.hpp). Usage: cmake --preset armhf (CMakePresets.json).
set(_dw_triplet arm-linux-gnueabihf)
set(_dw_cpu arm)
set(_dw_qemu qemu-arm)
include(${CMAKE_CURRENT_LIST_DIR}/linux-cross-common.cmake)
# GCC notes at every std::map<std::string, ...> call that the AAPCS parameter passing of such types changed in
# GCC 7.1; that matters only when linking objects from GCC < 7.1, which this build never does.
set(CMAKE_CXX_FLAGS_INIT "-Wno-psabi")
