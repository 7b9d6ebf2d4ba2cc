swarm_test(box_qp_test unit box_qp_test.cpp LIBS swarm_firmware)
swarm_test(flight_modes_test unit flight_modes_test.cpp LIBS swarm_firmware)
swarm_test(kalman_filter_test unit kalman_filter_test.cpp LIBS swarm_firmware)
swarm_test(kalman_disturbance_test unit kalman_disturbance_test.cpp LIBS swarm_firmware)
swarm_test(governor_test unit governor_test.cpp LIBS swarm_firmware)
swarm_test(mpc_test unit mpc_test.cpp LIBS swarm_firmware)
swarm_test(xbee_frame_test unit xbee_frame_test.cpp LIBS swarm_firmware)
swarm_test(radio_auth_test unit radio_auth_test.cpp LIBS swarm_firmware)
swarm_test(radio_reliability_test unit radio_reliability_test.cpp LIBS swarm_firmware)
swarm_test(radio_packets_test unit radio_packets_test.cpp LIBS swarm_firmware)
swarm_test(link_budget_test unit link_budget_test.cpp LIBS swarm_firmware)
# Replaces malloc to count allocations, so it lives in its own binary; sanitizers replace malloc
# themselves, so the asan preset leaves it out.
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  swarm_test(no_heap_test unit no_heap_test.cpp LIBS swarm_agent_lib)
endif()
# The solver against the double-precision oracle on the QPs of the shipped experiments.
swarm_test(box_qp_corpus_test unit box_qp_corpus_test.cpp LIBS swarm_firmware)
target_include_directories(box_qp_corpus_test PRIVATE ${PROJECT_SOURCE_DIR}/bench)
