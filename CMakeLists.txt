cmake_minimum_required(VERSION 3.25)
project(mav_swarm VERSION 0.1.0 LANGUAGES CXX)

# The host build carries everything; the mcu preset builds only the flight core (firmware/) with the
# arm-none-eabi toolchain so the core can never drift away from the microcontroller.
option(SWARM_HOST "Build host components: agent, tests, benchmarks" ON)
option(SWARM_WERROR "Treat warnings as errors" OFF)
option(SWARM_FUZZ "Build the libFuzzer targets (tests/fuzz) and the unit tests only, for the sanitizers" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_library(swarm_warnings INTERFACE)
target_compile_options(swarm_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion $<$<BOOL:${SWARM_WERROR}>:-Werror>)

add_subdirectory(firmware)

if(SWARM_HOST)
  enable_testing()
  add_subdirectory(common)
  add_subdirectory(idl)
  add_subdirectory(agent)
  add_subdirectory(groundstation)
  add_subdirectory(bridge)
  if(SWARM_FUZZ)
    # The sanitizer tree: the libFuzzer targets and the unit tests, on the same instrumented libraries.
    add_subdirectory(tests/fuzz)
    add_subdirectory(tests)
  else()
    add_subdirectory(tests)
    add_subdirectory(bench)
  endif()
endif()
