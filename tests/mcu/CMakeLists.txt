find_package(nlohmann_json REQUIRED)
# Runs the mcu preset's self-test image under QEMU; the ctest entry rebuilds that tree first (under
# the same lock as mcu_core_rules, so the two never build it at once).
add_executable(mcu_qp_test mcu_qp_test.cpp)
target_link_libraries(mcu_qp_test PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json swarm_warnings)
target_compile_definitions(mcu_qp_test PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" SWARM_MCU_BUILD_DIR="${SWARM_MCU_BUILD_DIR}")
add_dependencies(mcu_qp_test qp_corpus_pack)
add_test(NAME mcu_qp COMMAND sh -c "cmake --build '${SWARM_MCU_BUILD_DIR}' && '$<TARGET_FILE:mcu_qp_test>'")
set_tests_properties(mcu_qp PROPERTIES LABELS mcu RESOURCE_LOCK build_mcu TIMEOUT 900)

add_executable(mcu_sensor_test mcu_sensor_test.cpp)
find_package(Threads REQUIRED)
target_link_libraries(mcu_sensor_test PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json
  swarm_firmware Threads::Threads swarm_warnings)
target_compile_definitions(mcu_sensor_test PRIVATE SWARM_MCU_BUILD_DIR="${SWARM_MCU_BUILD_DIR}")
add_test(NAME mcu_sensor_port COMMAND sh -c "cmake --build '${SWARM_MCU_BUILD_DIR}' && '$<TARGET_FILE:mcu_sensor_test>'")
set_tests_properties(mcu_sensor_port PROPERTIES LABELS mcu RESOURCE_LOCK build_mcu TIMEOUT 300)

# The flight core's self-test image: configuration, same inputs as the host core, flights, figures.
add_executable(mcu_core_test mcu_core_test.cpp)
target_link_libraries(mcu_core_test PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json
  swarm_agent_lib swarm_warnings)
target_compile_definitions(mcu_core_test PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" SWARM_MCU_BUILD_DIR="${SWARM_MCU_BUILD_DIR}")
add_dependencies(mcu_core_test swarm-agent)
add_test(NAME mcu_core COMMAND sh -c "cmake --build '${SWARM_MCU_BUILD_DIR}' && '$<TARGET_FILE:mcu_core_test>'")
set_tests_properties(mcu_core PROPERTIES LABELS mcu RESOURCE_LOCK build_mcu TIMEOUT 600)

# The board support: clocks, watchdog, pulse output, the crash record across a reset.
add_executable(mcu_board_test mcu_board_test.cpp)
target_link_libraries(mcu_board_test PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json
  swarm_agent_lib swarm_warnings)
target_compile_definitions(mcu_board_test PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SWARM_MCU_BUILD_DIR="${SWARM_MCU_BUILD_DIR}")
add_test(NAME mcu_board COMMAND sh -c "cmake --build '${SWARM_MCU_BUILD_DIR}' && '$<TARGET_FILE:mcu_board_test>'")
set_tests_properties(mcu_board PROPERTIES LABELS mcu RESOURCE_LOCK build_mcu TIMEOUT 120)

# Hardware in the loop: swarm-fw under QEMU on a pty, swarm-agent hil on the other end, real time.
add_executable(mcu_hil_test mcu_hil_test.cpp)
target_link_libraries(mcu_hil_test PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json
  swarm_agent_lib swarm_warnings)
target_include_directories(mcu_hil_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/system)
target_compile_definitions(mcu_hil_test PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" SWARM_MCU_BUILD_DIR="${SWARM_MCU_BUILD_DIR}")
add_dependencies(mcu_hil_test swarm-agent)
add_test(NAME mcu_hil COMMAND sh -c "cmake --build '${SWARM_MCU_BUILD_DIR}' && '$<TARGET_FILE:mcu_hil_test>'")
set_tests_properties(mcu_hil PROPERTIES LABELS mcu RESOURCE_LOCK build_mcu TIMEOUT 120)

# The radio port: XBee API frames on USART2, decoded and answered on the MCU.
add_executable(mcu_radio_test mcu_radio_test.cpp)
target_link_libraries(mcu_radio_test PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json
  swarm_firmware Threads::Threads swarm_warnings)
target_compile_definitions(mcu_radio_test PRIVATE SWARM_MCU_BUILD_DIR="${SWARM_MCU_BUILD_DIR}")
add_test(NAME mcu_radio_port COMMAND sh -c "cmake --build '${SWARM_MCU_BUILD_DIR}' && '$<TARGET_FILE:mcu_radio_test>'")
set_tests_properties(mcu_radio_port PROPERTIES LABELS mcu RESOURCE_LOCK build_mcu TIMEOUT 300)
