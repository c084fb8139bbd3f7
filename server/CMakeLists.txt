# haptic-server: the real-time experiment server on Boost.Beast (server/README.md lists the files).
find_package(Boost 1.81 REQUIRED COMPONENTS url)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)

# Everything but main: the route handlers are testable without sockets.
add_library(haptics_server_lib STATIC
  src/app.cpp
  src/connection_limits.cpp
  src/experiments.cpp
  src/foxglove_backend.cpp
  src/foxglove_session.cpp
  src/handlers_experiments.cpp
  src/handlers_info.cpp
  src/handlers_jobs.cpp
  src/handlers_models.cpp
  src/handlers_reproduce.cpp
  src/handlers_sweeps.cpp
  src/http_session.cpp
  src/jobs.cpp
  src/listener.cpp
  src/openapi.cpp
  src/placement.cpp
  src/problem.cpp
  src/publisher.cpp
  src/recording.cpp
  src/recording_csv.cpp
  src/recording_file.cpp
  src/request.cpp
  src/router.cpp
  src/rt_loop.cpp
  src/server_config.cpp
  src/static_files.cpp
  src/status.cpp
  src/telemetry_frame.cpp
  src/ws_common.cpp
  src/ws_protocol.cpp
  src/ws_session.cpp
)
target_include_directories(haptics_server_lib PUBLIC src)
target_include_directories(haptics_server_lib SYSTEM PUBLIC ${Boost_INCLUDE_DIRS})
target_link_libraries(haptics_server_lib PUBLIC haptics_core haptics_mcap haptics_foxglove_protocol Boost::url spdlog::spdlog
                                                 Threads::Threads)
target_compile_definitions(haptics_server_lib PUBLIC BOOST_BEAST_USE_STD_STRING_VIEW BOOST_ASIO_NO_DEPRECATED)
target_compile_options(haptics_server_lib PRIVATE ${HAPTICS_WARNINGS})

add_executable(haptic-server src/main.cpp)
target_link_libraries(haptic-server PRIVATE haptics_server_lib)
haptics_link_optimized(haptic-server)
target_compile_options(haptic-server PRIVATE ${HAPTICS_WARNINGS})

# Load benchmark (bench/load.cpp): N experiments, one streaming client each.
add_executable(haptic-load-bench bench/load.cpp)
target_link_libraries(haptic-load-bench PRIVATE haptics_server_lib)
haptics_link_optimized(haptic-load-bench)
target_compile_options(haptic-load-bench PRIVATE ${HAPTICS_WARNINGS})

# The Foxglove WebSocket protocol: messages, the client-message handler (no sockets, no
# threads: unit tests and fuzzers link it alone) and the publisher's side (the hub).
add_library(haptics_foxglove_protocol STATIC src/foxglove_protocol.cpp src/foxglove_messages.cpp
            src/foxglove_parameters.cpp src/foxglove_hub.cpp)
target_include_directories(haptics_foxglove_protocol PUBLIC src)
target_link_libraries(haptics_foxglove_protocol PUBLIC haptics_core haptics_mcap)
target_compile_options(haptics_foxglove_protocol PRIVATE ${HAPTICS_WARNINGS})
