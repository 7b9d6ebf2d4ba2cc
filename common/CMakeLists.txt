# Host libraries every program shares, one folder each, none of them DDS.
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)

# The strict YAML reader every host program loads its configuration with (vehicles, experiments,
# scenarios, the radios file).
add_library(swarm_config STATIC config/src/config_reader.cpp config/src/radios_config.cpp config/src/config_dir.cpp
  config/src/ids.cpp)
target_include_directories(swarm_config PUBLIC config/include)
target_link_libraries(swarm_config PUBLIC yaml-cpp PRIVATE fmt::fmt swarm_warnings)

# Serial devices and pseudo-terminals of the radio path (swarm-agent --link xbee, swarm-bridge).
add_library(swarm_serial STATIC serial/src/serial_port.cpp)
target_include_directories(swarm_serial PUBLIC serial/include)
target_link_libraries(swarm_serial PRIVATE swarm_warnings)

# MCAP files (recordings, vehicle logs).
add_library(swarm_mcap STATIC mcap/src/mcap_writer.cpp mcap/src/mcap_reader.cpp mcap/src/mcap_reader_records.cpp
  mcap/src/mcap_reader_summary.cpp mcap/src/mcap_read_text.cpp)
target_include_directories(swarm_mcap PUBLIC mcap/include)
target_link_libraries(swarm_mcap PRIVATE swarm_firmware swarm_warnings)

# What the three programs share around their subcommands: stop signals, logging, the parse and
# its exit status, the program's own path, what --json prints when a command fails.
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
add_library(swarm_cli STATIC cli/src/signals.cpp cli/src/program.cpp cli/src/json_output.cpp)
target_include_directories(swarm_cli PUBLIC cli/include)
target_link_libraries(swarm_cli PUBLIC CLI11::CLI11 nlohmann_json::nlohmann_json swarm_firmware
  PRIVATE spdlog::spdlog swarm_warnings)

# The wall-clock stamp and the random instance id a host process puts on what it writes.
add_library(swarm_stamp STATIC stamp/src/stamps.cpp)
target_include_directories(swarm_stamp PUBLIC stamp/include)
target_link_libraries(swarm_stamp PRIVATE swarm_warnings)
