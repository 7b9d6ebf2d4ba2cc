# Images for the STM32F405/415 (built by the mcu preset only), run under QEMU by tests/mcu/:
# swarm-qp-selftest, the box QP's figures on the MCU; swarm-sensor-selftest, the MAVLink sensor
# port (USART1 by interrupt into the flight core's decoder).
add_library(swarm_mcu_board STATIC startup.cpp semihosting.cpp usart.cpp)
target_include_directories(swarm_mcu_board PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(swarm_mcu_board PRIVATE -fno-exceptions -fno-rtti)
target_link_libraries(swarm_mcu_board PRIVATE swarm_warnings)

set(SWARM_MCU_LINK_OPTIONS -T${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld -nostartfiles
    --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections -Wl,--print-memory-usage)

# swarm_mcu_image(NAME SOURCE): an image linked with the startup code, its vectors and drivers.
function(swarm_mcu_image name source)
  add_executable(${name} ${source})
  set_target_properties(${name} PROPERTIES SUFFIX ".elf"
    LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld)
  target_compile_options(${name} PRIVATE -fno-exceptions -fno-rtti)
  target_link_options(${name} PRIVATE ${SWARM_MCU_LINK_OPTIONS})
  # The board library whole, so that its reset handler, vectors and interrupt handlers are kept.
  target_link_libraries(${name} PRIVATE swarm_firmware swarm_warnings
    -Wl,--whole-archive swarm_mcu_board -Wl,--no-whole-archive)
endfunction()

swarm_mcu_image(swarm-qp-selftest qp_selftest.cpp)
swarm_mcu_image(swarm-sensor-selftest sensor_selftest.cpp)
