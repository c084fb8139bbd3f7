find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(core_tests
  bilateral_test.cpp
  config_test.cpp
  environment_test.cpp
  experiment_test.cpp
  memorize_test.cpp
  observer_test.cpp
  operator_test.cpp
  plant_test.cpp
  rls_test.cpp
  smnn_test.cpp
)
target_link_libraries(core_tests PRIVATE haptics_core GTest::gtest GTest::gtest_main)
target_compile_options(core_tests PRIVATE ${HAPTICS_WARNINGS})
target_compile_definitions(core_tests PRIVATE HAPTICS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)

# The CLI end to end: exit codes and outputs (tests/cli_test.sh).
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:hapticsim> ${PROJECT_SOURCE_DIR})

# Server API, stream and shutdown tests (tests/server/).
add_subdirectory(server)

# Browser tests of the dashboard (tests/web/).
add_subdirectory(web)
