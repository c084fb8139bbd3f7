find_package(benchmark REQUIRED)
add_executable(core_bench core_bench.cpp)
target_link_libraries(core_bench PRIVATE haptics_core benchmark::benchmark)
target_compile_options(core_bench PRIVATE ${HAPTICS_WARNINGS})
