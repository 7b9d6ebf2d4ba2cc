swarm_test(ids_test unit ids_test.cpp LIBS swarm_dds)
