# hal/: the Linux side of the data flow (frames in, frames out, the health line). Depends on the OS only.
add_library(driftwatch_hal_can STATIC can_socket.cpp event_loop.cpp frame_sender.cpp)
target_include_directories(driftwatch_hal_can PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(driftwatch_hal_can PRIVATE ${DRIFTWATCH_WARNINGS})

# The candump log format (can-utils `candump -L`): the daemon's offline replay and the host tools. No OS calls.
add_library(driftwatch_hal_candump STATIC candump.cpp)
target_include_directories(driftwatch_hal_candump PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(driftwatch_hal_candump PUBLIC driftwatch_protocol)
target_compile_options(driftwatch_hal_candump PRIVATE ${DRIFTWATCH_WARNINGS})

# The health output line. The gpiod backend is built only where libgpiod 1.6 (pkg-config) exists;
# the interface and the null backend always exist, so the daemon builds and runs without it.
add_library(driftwatch_hal_gpio STATIC health_line.cpp)
target_include_directories(driftwatch_hal_gpio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(driftwatch_hal_gpio PRIVATE ${DRIFTWATCH_WARNINGS})
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(GPIOD QUIET IMPORTED_TARGET libgpiod>=1.6)
endif()
if(GPIOD_FOUND)
  target_sources(driftwatch_hal_gpio PRIVATE health_line_gpiod.cpp)
  target_link_libraries(driftwatch_hal_gpio PRIVATE PkgConfig::GPIOD)
  target_compile_definitions(driftwatch_hal_gpio PUBLIC DRIFTWATCH_HAVE_GPIOD=1)
else()
  message(STATUS "driftwatch: libgpiod >= 1.6 not found, the health GPIO line is unavailable")
endif()
