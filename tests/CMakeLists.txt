find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(core_tests
  bilateral_test.cpp
  config_test.cpp
  environment_test.cpp
  experiment_test.cpp
  json_reader_test.cpp
  memorize_test.cpp
  observer_test.cpp
  operator_test.cpp
  paper_figures_test.cpp
  plant_test.cpp
  report_test.cpp
  rls_test.cpp
  score_test.cpp
  smnn_test.cpp
  smnn_kernel_test.cpp
  sweep_grid_test.cpp
  sweep_test.cpp
)
target_link_libraries(core_tests PRIVATE haptics_core GTest::gtest GTest::gtest_main)
target_compile_options(core_tests PRIVATE ${HAPTICS_WARNINGS})
target_compile_definitions(core_tests PRIVATE HAPTICS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)

# The MCAP writer, read back by a minimal reader written from the specification.
add_executable(mcap_tests mcap_writer_test.cpp)
target_link_libraries(mcap_tests PRIVATE haptics_mcap PkgConfig::ZSTD GTest::gtest GTest::gtest_main)
target_compile_options(mcap_tests PRIVATE ${HAPTICS_WARNINGS})
gtest_discover_tests(mcap_tests DISCOVERY_TIMEOUT 60)

# The CLI end to end: exit codes and outputs (tests/cli_test.sh).
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:hapticsim> ${PROJECT_SOURCE_DIR})
add_test(NAME cli_sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_cli_test.sh $<TARGET_FILE:hapticsim>)
# Link-time optimization changes no result: hapticsim against the same objects linked as usual.
if(TARGET hapticsim-no-lto)
  add_test(NAME lto_bit_identical
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lto_bit_identical.sh $<TARGET_FILE:hapticsim> $<TARGET_FILE:hapticsim-no-lto>)
  set_tests_properties(lto_bit_identical PROPERTIES TIMEOUT 120)
endif()
# docker/k8s/sweep-job.yaml: YAML, consistent with the Dockerfile, its arguments run shard by shard.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME k8s_sweep_job
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/k8s_manifest_test.py $<TARGET_FILE:hapticsim> ${PROJECT_SOURCE_DIR})
set_tests_properties(k8s_sweep_job PROPERTIES TIMEOUT 300)

# The fuzz harnesses' seeds and kept findings replay in CTest (fuzz_replay_*, defined
# in fuzz/CMakeLists.txt); libFuzzer runs are scripts/fuzz.sh (README).

# Server API, stream and shutdown tests (tests/server/).
add_subdirectory(server)

# MCAP and Foxglove interop through the official npm client libraries (tests/interop/).
add_subdirectory(interop)

# Browser tests of the dashboard (tests/web/).
add_subdirectory(web)

# Fidelity suite: every estimator scored pointwise over a matrix of cases (tests/fidelity/).
add_executable(fidelity fidelity/fidelity.cpp)
target_link_libraries(fidelity PRIVATE haptics_core)
target_compile_options(fidelity PRIVATE ${HAPTICS_WARNINGS})
add_test(NAME fidelity COMMAND fidelity)
set_tests_properties(fidelity PROPERTIES TIMEOUT 300)
# The full mode (seeds 1-10, the README's table, about 20 s): every case that meets the
# issue's targets there keeps meeting them.
add_test(NAME fidelity_full COMMAND fidelity --full)
set_tests_properties(fidelity_full PROPERTIES TIMEOUT 300)
# The pointwise comparison of runs behind the README's lead figures, against the scorer.
add_test(NAME compare_runs COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/fidelity/compare_runs_test.py $<TARGET_FILE:hapticsim>)
set_tests_properties(compare_runs PROPERTIES TIMEOUT 120)
add_test(NAME random_cases COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/fidelity/random_cases_test.py $<TARGET_FILE:hapticsim>)
set_tests_properties(random_cases PROPERTIES TIMEOUT 120)
# Out of the matrix, held as a ratchet: seed 11's 60 random cases flag 3 today (README,
# Outside the matrix); more means the estimator got worse where nobody tuned it.
add_test(NAME random_cases_ratchet COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/fidelity/random_cases.py $<TARGET_FILE:hapticsim> --seed 11 --cases 60 --max-flagged 3)
set_tests_properties(random_cases_ratchet PROPERTIES TIMEOUT 300)

# Ten-minute runs of each preset: the stiffness holds (tests/long_run_test.py).
add_test(NAME long_runs COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/long_run_test.py $<TARGET_FILE:hapticsim>)
set_tests_properties(long_runs PROPERTIES TIMEOUT 600)
