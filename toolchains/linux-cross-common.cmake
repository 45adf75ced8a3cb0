# Shared part of the Debian cross toolchain files (aarch64-linux-gnu.cmake, arm-linux-gnueabihf.cmake).
# The including file sets _dw_triplet (GNU triplet), _dw_cpu (CMAKE_SYSTEM_PROCESSOR) and _dw_qemu.
#
# Conventions (see docs/toolchains.md):
#  - Debian's cross g++ has sysroot "/": it reads /usr/<triplet>/include, then /usr/include (so Eigen, Catch2,
#    CLI11 and nlohmann-json headers just work), and links from /usr/<triplet>/lib and /usr/lib/<triplet>
#    (Debian multiarch: libgpiod-dev:arm64/armhf, installed by scripts/setup-cross.sh). CMAKE_SYSROOT stays unset.
#  - find_* therefore search the normal prefixes, with CMAKE_LIBRARY_ARCHITECTURE = the triplet: libraries
#    are found only in <prefix>/lib/<triplet> (and <prefix>/lib), never in the host's x86_64 folder, and
#    CMake package configs of header-only packages (Eigen3, Catch2, CLI11, nlohmann_json) resolve as on the host.
#    Configs of compiled x86 packages (benchmark, fmt) live in /usr/lib/x86_64-linux-gnu/cmake and are not seen.
#  - pkg-config reads only the target's .pc files.
#  - An optional .deb overlay (DRIFTWATCH_XSYSROOT, e.g. from `dpkg-deb -x`) is searched first, for machines
#    without multiarch.
#  - Tests run under qemu-user through CMAKE_CROSSCOMPILING_EMULATOR (ctest, try_run, Catch2 discovery).
#    -L /usr/<triplet> is the ELF interpreter prefix; LD_LIBRARY_PATH pins the cross libc that the binaries
#    were linked against (the multiarch libc6:<arch> under /lib/<triplet> may be a newer point release, and
#    ld.so and libc.so must come from the same build).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR ${_dw_cpu})
set(CMAKE_C_COMPILER ${_dw_triplet}-gcc)
set(CMAKE_CXX_COMPILER ${_dw_triplet}-g++)
set(CMAKE_LIBRARY_ARCHITECTURE ${_dw_triplet})

set(DRIFTWATCH_XSYSROOT "$ENV{DRIFTWATCH_XSYSROOT}" CACHE PATH "Optional .deb overlay with target libraries")
set(_dw_ld_path "/usr/${_dw_triplet}/lib")
if(DRIFTWATCH_XSYSROOT)
  list(PREPEND CMAKE_PREFIX_PATH "${DRIFTWATCH_XSYSROOT}/usr")
  set(_dw_ld_path "${_dw_ld_path}:${DRIFTWATCH_XSYSROOT}/usr/lib/${_dw_triplet}")
endif()

# Host programs (code generators, pkg-config) are host programs; never look for them in a target folder.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)

# pkg-config: target .pc files only (the overlay's first).
set(_dw_pc_libdir "/usr/lib/${_dw_triplet}/pkgconfig:/usr/share/pkgconfig")
if(DRIFTWATCH_XSYSROOT)
  set(_dw_pc_libdir "${DRIFTWATCH_XSYSROOT}/usr/lib/${_dw_triplet}/pkgconfig:${_dw_pc_libdir}")
endif()
set(ENV{PKG_CONFIG_LIBDIR} "${_dw_pc_libdir}")
set(ENV{PKG_CONFIG_PATH} "")

find_program(_dw_qemu_path ${_dw_qemu})
if(_dw_qemu_path)
  set(CMAKE_CROSSCOMPILING_EMULATOR
      "${_dw_qemu_path};-L;/usr/${_dw_triplet};-E;LD_LIBRARY_PATH=${_dw_ld_path}")
else()
  message(WARNING "${_dw_qemu} not found (Debian package qemu-user): cross-built tests cannot run")
endif()
