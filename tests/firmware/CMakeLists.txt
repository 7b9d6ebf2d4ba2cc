swarm_test(box_qp_test unit box_qp_test.cpp LIBS swarm_firmware)
swarm_test(flight_modes_test unit flight_modes_test.cpp LIBS swarm_firmware)
