# The core: one small library per concept, each in its own folder (sf/, fixed/, stats/, model/, ...).
# Fixed-point parts build with -fno-exceptions -fno-rtti and no heap; Eigen parts are hosted-only.
add_library(driftwatch_core_headers INTERFACE)
target_include_directories(driftwatch_core_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(driftwatch_core_headers INTERFACE DRIFTWATCH_SF_MAX_ORDER=${DRIFTWATCH_SF_MAX_ORDER})
if(DRIFTWATCH_BARE_METAL)
  # push_block() keeps a chunk of angle points on the stack, 8 * (2 history + 1.5 points) bytes:
  # 4 KiB with 64 + 256 here (54 KiB with the hosted 256 + 4096). The monitor buffers 256 samples per axis
  # for it (2 KiB each; 1024 hosted, one evaluation block per push_block()).
  target_compile_definitions(driftwatch_core_headers INTERFACE DRIFTWATCH_SF_BLOCK_POINTS=256
                             DRIFTWATCH_SF_BLOCK_HISTORY=64 DRIFTWATCH_MONITOR_PUSH_BATCH=256)
endif()

# Each subfolder with a CMakeLists.txt defines its own target(s).
file(GLOB _core_subdirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _core_subdirs)
# Order matters for dependencies: fixed, sf, stats first.
set(_core_order fixed sf stats)
foreach(d ${_core_subdirs})
  if(NOT d IN_LIST _core_order)
    list(APPEND _core_order ${d})
  endif()
endforeach()
foreach(d ${_core_order})
  if(NOT IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${d})
    continue()
  endif()
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    message(FATAL_ERROR "core/${d} has no CMakeLists.txt: every core folder defines its library")
  endif()
  if(DRIFTWATCH_BARE_METAL AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/HOSTED_ONLY)
    continue()
  endif()
  add_subdirectory(${d})
endforeach()
