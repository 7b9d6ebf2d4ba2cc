# Images for the STM32F405/415 (built by the mcu preset only). swarm-qp-selftest: the box QP's
# figures on the MCU under QEMU (tests/mcu/).
add_library(swarm_mcu_board STATIC startup.cpp semihosting.cpp)
target_include_directories(swarm_mcu_board PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(swarm_mcu_board PRIVATE -fno-exceptions -fno-rtti)
target_link_libraries(swarm_mcu_board PRIVATE swarm_warnings)

set(SWARM_MCU_LINK_OPTIONS -T${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld -nostartfiles
    --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections -Wl,--print-memory-usage)

add_executable(swarm-qp-selftest qp_selftest.cpp)
set_target_properties(swarm-qp-selftest PROPERTIES SUFFIX ".elf"
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld)
target_compile_options(swarm-qp-selftest PRIVATE -fno-exceptions -fno-rtti)
target_link_options(swarm-qp-selftest PRIVATE ${SWARM_MCU_LINK_OPTIONS})
# The board library last, so that its reset handler and vectors are kept (--whole-archive).
target_link_libraries(swarm-qp-selftest PRIVATE swarm_firmware swarm_warnings
  -Wl,--whole-archive swarm_mcu_board -Wl,--no-whole-archive)
