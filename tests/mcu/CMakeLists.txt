find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)

# swarm_mcu_test(TEST BINARY SOURCE TIMEOUT [LIBS lib...] [DEPENDS target...]): a test that runs an
# image of the mcu preset under QEMU. The ctest entry rebuilds that tree first, under the same lock
# as mcu_core_rules, so two tests never build it at once.
function(swarm_mcu_test test binary source timeout)
  cmake_parse_arguments(ARG "" "" "LIBS;DEPENDS" ${ARGN})
  add_executable(${binary} ${source})
  target_link_libraries(${binary} PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json
    Threads::Threads swarm_warnings ${ARG_LIBS})
  target_include_directories(${binary} PRIVATE ${PROJECT_SOURCE_DIR}/tests/system
    ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(${binary} PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" SWARM_MCU_BUILD_DIR="${SWARM_MCU_BUILD_DIR}")
  if(ARG_DEPENDS)
    add_dependencies(${binary} ${ARG_DEPENDS})
  endif()
  add_test(NAME ${test} COMMAND sh -c "cmake --build '${SWARM_MCU_BUILD_DIR}' && '$<TARGET_FILE:${binary}>'")
  set_tests_properties(${test} PROPERTIES LABELS mcu RESOURCE_LOCK build_mcu TIMEOUT ${timeout})
endfunction()

# The box QP's figures on the MCU, on the packed corpus.
swarm_mcu_test(mcu_qp mcu_qp_test mcu_qp_test.cpp 900 DEPENDS qp_corpus_pack)
# The sensor port: MAVLink on USART1, decoded on the MCU.
swarm_mcu_test(mcu_sensor_port mcu_sensor_test mcu_sensor_test.cpp 300 LIBS swarm_firmware)
# The flight core's self-test image: configuration, same inputs as the host core, flights, figures.
swarm_mcu_test(mcu_core mcu_core_test mcu_core_test.cpp 600 LIBS swarm_agent_lib DEPENDS swarm-agent)
# The board support: clocks, watchdog, pulse output, the crash record across a reset.
swarm_mcu_test(mcu_board mcu_board_test mcu_board_test.cpp 120 LIBS swarm_agent_lib)
# Hardware in the loop: swarm-fw under QEMU on a pty, swarm-agent hil on the other end, real time.
swarm_mcu_test(mcu_hil mcu_hil_test mcu_hil_test.cpp 180 LIBS swarm_agent_lib swarm_dds DEPENDS swarm-agent swarm-bridge)
# The radio port: XBee API frames on USART2, decoded and answered on the MCU.
swarm_mcu_test(mcu_radio_port mcu_radio_test mcu_radio_test.cpp 300 LIBS swarm_firmware)
# The MCU vehicles in the swarm: configs/scenarios/mcu.yaml launched, formations watched on DDS.
swarm_mcu_test(mcu_swarm mcu_swarm_test mcu_swarm_test.cpp 300 LIBS swarm_gs_link DEPENDS swarm-gs swarm-agent swarm-bridge)
# The radio session across a restart of the image: recorded radio bytes refused, a new one agreed.
swarm_mcu_test(mcu_session mcu_session_test mcu_session_test.cpp 120 LIBS swarm_firmware swarm_serial swarm_config
  DEPENDS swarm-agent swarm-bridge)
# The longest ones first (ctest orders a fresh tree by COST): started last, mcu_swarm's minute and a
# half under the shared lock ran with the other core idle.
set_tests_properties(mcu_swarm PROPERTIES COST 90)
set_tests_properties(mcu_hil PROPERTIES COST 22)
