find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(fmt REQUIRED)

# Identification (swarm-gs identify): pure computation, no DDS and no flight core, so its
# least-squares solves may use Eigen's dynamic matrices (the core's EIGEN_NO_MALLOC is not here).
add_library(swarm_gs_identify STATIC identify/src/identify.cpp)
target_include_directories(swarm_gs_identify PUBLIC identify/include)
target_include_directories(swarm_gs_identify SYSTEM PRIVATE ${EIGEN3_INCLUDE_DIR})
target_link_libraries(swarm_gs_identify PRIVATE fmt::fmt swarm_warnings)

# Planning (formations, assignment, path kinds, sampled plans): pure computation, no DDS. The plan
# sender, which puts plans on DDS, is in this room too but in swarm_gs_lib.
add_library(swarm_gs_plan STATIC plan/src/assignment.cpp plan/src/path.cpp plan/src/formation.cpp plan/src/plan.cpp
  plan/src/path_kinds.cpp)
target_include_directories(swarm_gs_plan PUBLIC plan/include)
target_link_libraries(swarm_gs_plan PRIVATE swarm_firmware fmt::fmt swarm_warnings)

add_library(swarm_gs_lib STATIC src/swarm_view.cpp src/commander.cpp src/heartbeat.cpp src/scenario.cpp src/mission.cpp
  src/agent_processes.cpp plan/src/plan_sender.cpp src/recorder.cpp src/csv_export.cpp src/flight_report.cpp
  src/flight_plots.cpp src/onboard_log.cpp src/credentials.cpp)
target_include_directories(swarm_gs_lib PUBLIC include)
target_link_libraries(swarm_gs_lib PUBLIC swarm_gs_plan swarm_gs_identify swarm_dds swarm_config swarm_mcap swarm_firmware PRIVATE fmt::fmt swarm_warnings)

add_executable(swarm-gs src/main.cpp src/cli_common.cpp src/cli_launch.cpp src/cli_plan.cpp src/cli_record.cpp src/cli_export.cpp src/cli_report.cpp src/cli_replay.cpp
  src/cli_identify.cpp)
target_link_libraries(swarm-gs PRIVATE swarm_gs_lib swarm_cli spdlog::spdlog
  nlohmann_json::nlohmann_json swarm_warnings)
