# Images for the STM32F405/415 (built by the mcu preset only), run under QEMU by tests/mcu/:
# swarm-qp-selftest, the box QP's figures on the MCU; swarm-sensor-selftest, the MAVLink sensor
# port (USART1 by interrupt into the flight core's decoder); swarm-radio-selftest, the XBee port
# (USART2, decoded and answered with the core's codec); swarm-core-selftest, the control step
# in flight; swarm-board-selftest, the board support and the crash record across a reset.
add_library(swarm_mcu_board STATIC startup.cpp semihosting.cpp usart.cpp clock.cpp watchdog.cpp boot_nonce.cpp
  crash_record.cpp pulse_output.cpp)
target_include_directories(swarm_mcu_board PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(swarm_mcu_board PUBLIC swarm_firmware)
target_compile_options(swarm_mcu_board PRIVATE -fno-exceptions -fno-rtti)
target_link_libraries(swarm_mcu_board PRIVATE swarm_warnings)

set(SWARM_MCU_LINK_OPTIONS -T${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld -nostartfiles
    --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections -Wl,--print-memory-usage)

# swarm_mcu_image(NAME SOURCE...): an image linked with the startup code, its vectors and drivers.
function(swarm_mcu_image name)
  add_executable(${name} ${ARGN})
  set_target_properties(${name} PROPERTIES SUFFIX ".elf"
    LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld)
  target_compile_options(${name} PRIVATE -fno-exceptions -fno-rtti)
  target_link_options(${name} PRIVATE ${SWARM_MCU_LINK_OPTIONS})
  # The board library whole, so that its reset handler, vectors and interrupt handlers are kept.
  target_link_libraries(${name} PRIVATE swarm_firmware swarm_warnings
    -Wl,--whole-archive swarm_mcu_board -Wl,--no-whole-archive)
endfunction()

# Self-tests report a fault and exit (selftest_fault.cpp) instead of resetting.
swarm_mcu_image(swarm-qp-selftest qp_selftest.cpp selftest_fault.cpp)
swarm_mcu_image(swarm-sensor-selftest sensor_selftest.cpp selftest_fault.cpp)
swarm_mcu_image(swarm-radio-selftest radio_selftest.cpp selftest_fault.cpp)

# The vehicle compiled in: swarm-agent (from the host build) reads the vehicle file with the reader
# every simulated vehicle uses and writes the core's configuration, and for the self-test the
# simulated airframe, as headers.
set(SWARM_HOST_BIN_DIR "${PROJECT_SOURCE_DIR}/build/bin" CACHE PATH
  "Programs of the host build; its swarm-agent generates the vehicle headers")
set(SWARM_VEHICLE "${PROJECT_SOURCE_DIR}/configs/vehicles/tricopter-2015.yaml" CACHE FILEPATH
  "Vehicle file compiled into the images")
if(NOT EXISTS "${SWARM_HOST_BIN_DIR}/swarm-agent")
  message(FATAL_ERROR "${SWARM_HOST_BIN_DIR}/swarm-agent not found: the images compile the vehicle "
    "file in with the host's swarm-agent. Build the host first (bash scripts/build.sh), or set "
    "SWARM_HOST_BIN_DIR.")
endif()
set(SWARM_VEHICLE_HEADERS ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_command(OUTPUT ${SWARM_VEHICLE_HEADERS}/vehicle_config.hpp ${SWARM_VEHICLE_HEADERS}/vehicle_plant.hpp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${SWARM_VEHICLE_HEADERS}
  COMMAND "${SWARM_HOST_BIN_DIR}/swarm-agent" vehicle "${SWARM_VEHICLE}"
    --header ${SWARM_VEHICLE_HEADERS}/vehicle_config.hpp
    --plant-header ${SWARM_VEHICLE_HEADERS}/vehicle_plant.hpp
  DEPENDS "${SWARM_HOST_BIN_DIR}/swarm-agent" "${SWARM_VEHICLE}"
  COMMENT "Compiling in the vehicle ${SWARM_VEHICLE}")

# swarm-core-selftest: the core flies against the agent's plant model (the simulated airframe, the
# same code as every simulated vehicle's) compiled into the image.
swarm_mcu_image(swarm-core-selftest core_selftest.cpp selftest_fault.cpp ${PROJECT_SOURCE_DIR}/agent/src/plant.cpp
  ${SWARM_VEHICLE_HEADERS}/vehicle_config.hpp ${SWARM_VEHICLE_HEADERS}/vehicle_plant.hpp)
target_include_directories(swarm-core-selftest PRIVATE ${SWARM_VEHICLE_HEADERS} ${PROJECT_SOURCE_DIR}/agent/include)

# swarm-board-selftest: clocks, watchdog, pulse output, and a deliberate fault whose crash record
# the next boot reports (the default after_fault: a reset).
swarm_mcu_image(swarm-board-selftest board_selftest.cpp ${SWARM_VEHICLE_HEADERS}/vehicle_config.hpp)
target_include_directories(swarm-board-selftest PRIVATE ${SWARM_VEHICLE_HEADERS})

# swarm-fw: the flight image, and its raw binary for a flash programmer.
swarm_mcu_image(swarm-fw flight_main.cpp ${SWARM_VEHICLE_HEADERS}/vehicle_config.hpp)
target_include_directories(swarm-fw PRIVATE ${SWARM_VEHICLE_HEADERS})
add_custom_command(TARGET swarm-fw POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:swarm-fw> ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/swarm-fw.bin
  COMMAND arm-none-eabi-size $<TARGET_FILE:swarm-fw>
  BYPRODUCTS ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/swarm-fw.bin
  COMMENT "swarm-fw.bin, and the image's footprint")
