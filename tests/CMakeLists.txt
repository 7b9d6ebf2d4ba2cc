find_package(GTest REQUIRED)
include(GoogleTest)

# swarm_test(NAME LABEL src... LIBS lib...): one GoogleTest binary, its cases registered with ctest
# under the given label (unit, system, mcu, fuzz, slow, sanitized). The sanitizer tree (fuzz
# preset) builds the unit tests and the sanitized ones (system tests of its sanitized programs)
# only, gathered in the target unit_all.
function(swarm_test name label)
  if(SWARM_FUZZ AND NOT label MATCHES "^(unit|sanitized)$")
    return()
  endif()
  set_property(GLOBAL APPEND PROPERTY SWARM_UNIT_TESTS ${name})
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main swarm_warnings ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(${name} PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  # A hung case fails after 5 minutes instead of blocking the run for ctest's default 25.
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} TIMEOUT 300 DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(firmware)
add_subdirectory(agent)
add_subdirectory(common)
add_subdirectory(idl)
add_subdirectory(groundstation)
add_subdirectory(bridge)
if(SWARM_FUZZ)
  # The command programs under ASan and UBSan against swarms that do not answer, answer slowly, or
  # are still being discovered.
  find_package(nlohmann_json REQUIRED)
  swarm_test(no_abort_test sanitized system/no_abort_test.cpp LIBS nlohmann_json::nlohmann_json)
  target_include_directories(no_abort_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/system)
  # The unit tests that run the programs (the CLI's) need them in this tree too.
  get_property(unit_tests GLOBAL PROPERTY SWARM_UNIT_TESTS)
  add_custom_target(unit_all DEPENDS ${unit_tests} swarm-agent swarm-gs)
  return()
endif()
add_subdirectory(system)

# The flight core as built by the mcu preset keeps the core's rules (no runtime needs, no statics).
# The test rebuilds that tree first, so it never checks a stale archive.
set(SWARM_MCU_BUILD_DIR ${PROJECT_SOURCE_DIR}/build-mcu CACHE PATH
  "Build tree of the mcu preset, rebuilt and checked by the mcu_core_rules test")
add_test(NAME mcu_core_rules
  COMMAND sh -c "cmake --build '${SWARM_MCU_BUILD_DIR}' && '${PROJECT_SOURCE_DIR}/scripts/check-mcu-core.sh' '${SWARM_MCU_BUILD_DIR}/lib/libswarm_firmware.a'")
set_tests_properties(mcu_core_rules PROPERTIES LABELS mcu RESOURCE_LOCK build_mcu)
add_subdirectory(mcu)
