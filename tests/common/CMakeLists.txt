find_package(nlohmann_json REQUIRED)

swarm_test(config_reader_test unit config_reader_test.cpp LIBS swarm_config)
swarm_test(radios_config_test unit radios_config_test.cpp LIBS swarm_config)
swarm_test(serial_port_test unit serial_port_test.cpp LIBS swarm_serial)
# nlohmann_json: for the output of the independent MCAP reader (tests/tools/mcap-reader/read.mjs).
foreach(name mcap_writer_test mcap_writer_crash_test mcap_writer_node_reader_test)
  swarm_test(${name} unit ${name}.cpp LIBS swarm_mcap nlohmann_json::nlohmann_json)
endforeach()
foreach(name mcap_reader_test mcap_reader_damage_test mcap_reader_crafted_test)
  swarm_test(${name} unit ${name}.cpp LIBS swarm_mcap)
endforeach()
swarm_test(ids_test unit ids_test.cpp LIBS swarm_config)
swarm_test(json_output_test unit json_output_test.cpp LIBS swarm_cli)
