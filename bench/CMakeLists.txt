find_package(benchmark REQUIRED)
add_executable(bench_flight_core flight_core_bench.cpp)
target_link_libraries(bench_flight_core PRIVATE swarm_agent_lib benchmark::benchmark swarm_warnings)
target_compile_definitions(bench_flight_core PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
