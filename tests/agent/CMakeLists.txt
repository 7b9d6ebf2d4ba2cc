swarm_test(plant_test unit plant_test.cpp LIBS swarm_agent_lib)
swarm_test(hil_plant_test unit hil_plant_test.cpp LIBS swarm_agent_lib)
add_dependencies(hil_plant_test swarm-agent)
swarm_test(plan_follower_test unit plan_follower_test.cpp LIBS swarm_agent_lib)
swarm_test(sensors_test unit sensors_test.cpp LIBS swarm_agent_lib)
swarm_test(closed_loop_test unit closed_loop_test.cpp LIBS swarm_agent_lib)
swarm_test(cli_experiment_test unit cli_experiment_test.cpp LIBS swarm_agent_lib)
add_dependencies(cli_experiment_test swarm-agent)
swarm_test(radio_vehicle_test unit radio_vehicle_test.cpp LIBS swarm_agent_lib swarm_config)

# The vehicle file compiled in, as the mcu build does it: the header written by swarm-agent vehicle
# from the shipped vehicle, included by the test and compared with the host's reading.
set(SWARM_TEST_VEHICLE ${PROJECT_SOURCE_DIR}/configs/vehicles/tricopter-2015.yaml)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/vehicle_config.hpp
  ${CMAKE_CURRENT_BINARY_DIR}/generated/vehicle_plant.hpp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/generated
  COMMAND swarm-agent vehicle ${SWARM_TEST_VEHICLE}
    --header ${CMAKE_CURRENT_BINARY_DIR}/generated/vehicle_config.hpp
    --plant-header ${CMAKE_CURRENT_BINARY_DIR}/generated/vehicle_plant.hpp
  DEPENDS swarm-agent ${SWARM_TEST_VEHICLE}
  COMMENT "Generating the vehicle headers of ${SWARM_TEST_VEHICLE}")
swarm_test(vehicle_header_test unit vehicle_header_test.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/generated/vehicle_config.hpp LIBS swarm_agent_lib)
target_include_directories(vehicle_header_test PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(vehicle_header_test PRIVATE SWARM_TEST_VEHICLE="${SWARM_TEST_VEHICLE}")
add_dependencies(vehicle_header_test swarm-agent)
swarm_test(onboard_commands_test unit onboard_commands_test.cpp LIBS swarm_agent_lib)
swarm_test(failsafe_test unit failsafe_test.cpp LIBS swarm_agent_lib)
swarm_test(faults_test unit faults_test.cpp LIBS swarm_agent_lib)
swarm_test(vehicle_config_test unit vehicle_config_test.cpp LIBS swarm_agent_lib)
find_package(nlohmann_json REQUIRED)
swarm_test(dds_link_test unit dds_link_test.cpp LIBS swarm_agent_dds nlohmann_json::nlohmann_json)
add_dependencies(dds_link_test swarm-agent swarm-gs)
