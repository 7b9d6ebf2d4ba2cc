find_package(nlohmann_json REQUIRED)
find_package(benchmark REQUIRED)
add_executable(bench_flight_core flight_core_bench.cpp)
target_link_libraries(bench_flight_core PRIVATE swarm_agent_lib benchmark::benchmark swarm_warnings)
target_compile_definitions(bench_flight_core PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(bench_flight_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(bench_swarm_dds swarm_dds_bench.cpp)
target_link_libraries(bench_swarm_dds PRIVATE swarm_gs_launch swarm_stamp swarm_warnings)
target_compile_definitions(bench_swarm_dds PRIVATE SWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(bench_swarm_dds swarm-agent)

add_executable(bench_record record_bench.cpp)
target_link_libraries(bench_record PRIVATE swarm_gs_launch swarm_stamp nlohmann_json::nlohmann_json swarm_warnings)
target_compile_definitions(bench_record PRIVATE SWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(bench_record swarm-agent swarm-gs)

add_executable(bench_radio radio_bench.cpp)
target_link_libraries(bench_radio PRIVATE swarm_gs_launch swarm_stamp nlohmann_json::nlohmann_json swarm_warnings)
target_compile_definitions(bench_radio PRIVATE SWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(bench_radio swarm-agent swarm-gs swarm-bridge)

# Writes tests/firmware/data/qp_corpus.txt (see qp_corpus.hpp).
add_executable(qp_corpus_dump qp_corpus_dump.cpp)
target_link_libraries(qp_corpus_dump PRIVATE swarm_agent_lib swarm_warnings)
target_compile_definitions(qp_corpus_dump PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Packs the QP corpus for the MCU self-test (firmware/mcu/qp_selftest.cpp).
add_executable(qp_corpus_pack qp_corpus_pack.cpp)
target_link_libraries(qp_corpus_pack PRIVATE swarm_firmware swarm_warnings)

add_executable(bench_soak soak_bench.cpp)
target_link_libraries(bench_soak PRIVATE swarm_gs_link swarm_warnings)
target_compile_definitions(bench_soak PRIVATE SWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(bench_soak swarm-agent)

add_executable(bench_plan plan_bench.cpp)
target_link_libraries(bench_plan PRIVATE swarm_gs_plan nlohmann_json::nlohmann_json swarm_warnings)

add_executable(bench_swarm_scale swarm_scale_bench.cpp)
target_link_libraries(bench_swarm_scale PRIVATE swarm_gs_launch swarm_stamp nlohmann_json::nlohmann_json swarm_warnings)
target_compile_definitions(bench_swarm_scale PRIVATE SWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(bench_swarm_scale swarm-agent swarm-gs)

add_executable(bench_serve serve_bench.cpp)
target_link_libraries(bench_serve PRIVATE swarm_gs_launch swarm_stamp nlohmann_json::nlohmann_json swarm_warnings)
target_compile_definitions(bench_serve PRIVATE SWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bench_serve swarm-agent swarm-gs)
