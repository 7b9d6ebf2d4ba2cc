swarm_test(radio_air_test unit radio_air_test.cpp LIBS swarm_bridge_lib)
