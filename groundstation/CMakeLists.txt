find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)

# swarm-gs, grouped by capability; each room is a library with its public headers in
# ROOM/include/swarm/groundstation/. The pure computations (plan, identify) need no DDS.

# Identification (swarm-gs identify): pure computation, no DDS and no flight core, so its
# least-squares solves may use Eigen's dynamic matrices (the core's EIGEN_NO_MALLOC is not here).
add_library(swarm_gs_identify STATIC identify/src/identify.cpp identify/src/identify_smoothing.cpp)
target_include_directories(swarm_gs_identify PUBLIC identify/include)
target_include_directories(swarm_gs_identify SYSTEM PRIVATE ${EIGEN3_INCLUDE_DIR})
target_link_libraries(swarm_gs_identify PRIVATE fmt::fmt swarm_warnings)

# Planning (formations, assignment, path kinds, sampled plans): pure computation, no DDS.
add_library(swarm_gs_plan STATIC plan/src/assignment.cpp plan/src/closest_pair.cpp plan/src/path.cpp plan/src/formation.cpp plan/src/plan.cpp
  plan/src/path_kinds.cpp)
target_include_directories(swarm_gs_plan PUBLIC plan/include)
target_link_libraries(swarm_gs_plan PRIVATE swarm_firmware fmt::fmt swarm_warnings)

# The ground station's link to the swarm on DDS: the swarm as it is seen, commands and their
# answers, the heartbeat vehicles hold on; and the plan sender, which puts planning's plans on DDS.
add_library(swarm_gs_link STATIC link/src/swarm_view.cpp link/src/commander.cpp link/src/heartbeat.cpp
  link/src/vehicle_json.cpp plan/src/plan_sender.cpp)
target_include_directories(swarm_gs_link PUBLIC link/include)
target_link_libraries(swarm_gs_link PUBLIC swarm_gs_plan swarm_dds swarm_core_msgs swarm_firmware nlohmann_json::nlohmann_json
  PRIVATE swarm_stamp fmt::fmt swarm_warnings)

# Launch: scenarios, missions, the processes of a simulated swarm, its DDS Security identities.
add_library(swarm_gs_launch STATIC launch/src/scenario.cpp launch/src/mission.cpp launch/src/agent_processes.cpp
  launch/src/credentials.cpp launch/src/launch.cpp launch/src/launch_processes.cpp launch/src/launch_flight.cpp
  launch/src/launch_landing.cpp launch/src/launch_report.cpp)
target_include_directories(swarm_gs_launch PUBLIC launch/include)
target_link_libraries(swarm_gs_launch PUBLIC swarm_gs_link swarm_config PRIVATE swarm_cli swarm_stamp spdlog::spdlog
  nlohmann_json::nlohmann_json fmt::fmt swarm_warnings)

# Recording: the recorder, its export, report and plots, onboard logs, replay.
add_library(swarm_gs_record STATIC record/src/recorder.cpp record/src/csv_export.cpp record/src/flight_report.cpp
  record/src/flight_plots.cpp record/src/onboard_log.cpp record/src/replay.cpp)
target_include_directories(swarm_gs_record PUBLIC record/include)
target_link_libraries(swarm_gs_record PUBLIC swarm_gs_link swarm_gs_identify swarm_mcap PRIVATE swarm_stamp spdlog::spdlog
  fmt::fmt swarm_warnings)

# Live view (swarm-gs serve): the Foxglove WebSocket server, the scene it derives, playback of
# recordings, the web dashboard. websocketpp 0.8.2 (Debian 12) does not build as C++20, so the one
# file that includes it is built as C++17 and keeps it out of every header.
set(web_files index.html app.js style.css)
set(web_sources)
foreach(f IN LISTS web_files)
  list(APPEND web_sources ${CMAKE_CURRENT_SOURCE_DIR}/serve/web/${f})
endforeach()
string(REPLACE ";" "," web_files_arg "${web_files}")
set(web_assets_cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/web_assets.cpp)
add_custom_command(OUTPUT ${web_assets_cpp}
  COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/serve/web -DFILES=${web_files_arg}
          -DOUT=${web_assets_cpp} -P ${CMAKE_CURRENT_SOURCE_DIR}/serve/web_assets.cmake
  DEPENDS ${web_sources} ${CMAKE_CURRENT_SOURCE_DIR}/serve/web_assets.cmake
  COMMENT "Building the dashboard's files in")
add_library(swarm_gs_ws STATIC serve/src/ws_endpoint.cpp)
set_target_properties(swarm_gs_ws PROPERTIES CXX_STANDARD 17)
target_include_directories(swarm_gs_ws PUBLIC serve/include)
target_link_libraries(swarm_gs_ws PRIVATE Threads::Threads swarm_warnings)
add_library(swarm_gs_serve STATIC serve/src/foxglove_server.cpp serve/src/scene.cpp serve/src/live_channels.cpp
  serve/src/playback.cpp serve/src/dashboard.cpp ${web_assets_cpp})
target_include_directories(swarm_gs_serve PUBLIC serve/include)
target_link_libraries(swarm_gs_serve PUBLIC swarm_gs_ws swarm_gs_record swarm_gs_link nlohmann_json::nlohmann_json
  PRIVATE swarm_config swarm_stamp swarm_firmware spdlog::spdlog fmt::fmt swarm_warnings)

# The command line: one file per subcommand group.
add_executable(swarm-gs cli/main.cpp cli/cli_common.cpp cli/cli_launch.cpp cli/cli_discovery_server.cpp cli/cli_plan.cpp cli/cli_record.cpp
  cli/cli_export.cpp cli/cli_report.cpp cli/cli_replay.cpp cli/cli_identify.cpp cli/cli_serve.cpp)
target_link_libraries(swarm-gs PRIVATE swarm_gs_launch swarm_gs_record swarm_gs_serve swarm_cli swarm_stamp spdlog::spdlog
  nlohmann_json::nlohmann_json swarm_warnings)
