# core: the simulation. Pure computation: no threads, sockets, files or logging.
add_library(haptics_core
  src/config.cpp
  src/environment.cpp
  src/experiment.cpp
  src/memorize.cpp
  src/operator.cpp
  src/report.cpp
  src/rls.cpp
  src/smnn.cpp
  src/telemetry.cpp
)
target_include_directories(haptics_core PUBLIC include)
target_link_libraries(haptics_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_options(haptics_core PRIVATE ${HAPTICS_WARNINGS})
