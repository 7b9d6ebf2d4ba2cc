swarm_test(answer_memory_test unit answer_memory_test.cpp LIBS swarm_dds)
swarm_test(participant_test unit participant_test.cpp LIBS swarm_dds)
swarm_test(discovery_test unit discovery_test.cpp LIBS swarm_dds)
swarm_test(participant_ports_test unit participant_ports_test.cpp LIBS swarm_dds)
