foreach(name radio_air_test radio_air_load_test radio_air_broadcast_test)
  swarm_test(${name} unit ${name}.cpp LIBS swarm_bridge_lib)
endforeach()
