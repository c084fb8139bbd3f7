find_package(benchmark REQUIRED)
add_executable(core_bench core_bench.cpp)
target_link_libraries(core_bench PRIVATE haptics_core benchmark::benchmark)
haptics_link_optimized(core_bench)
target_compile_options(core_bench PRIVATE ${HAPTICS_WARNINGS})

# Sweep wall time on 1, 2 and 4 threads (README: Sweeps).
add_executable(sweep_bench sweep_bench.cpp)
target_link_libraries(sweep_bench PRIVATE haptics_core benchmark::benchmark)
haptics_link_optimized(sweep_bench)
target_compile_options(sweep_bench PRIVATE ${HAPTICS_WARNINGS})
