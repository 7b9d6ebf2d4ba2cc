find_package(GTest REQUIRED)
include(GoogleTest)

# swarm_test(NAME LABEL src... LIBS lib...): one GoogleTest binary, its cases registered with ctest
# under the given label (unit, system, mcu, fuzz, slow).
function(swarm_test name label)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main swarm_warnings ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(firmware)
add_subdirectory(agent)
