# server tests: pure route/path/config tests without sockets (GoogleTest), and
# API tests that start the real haptic-server on an ephemeral loopback port (python3
# standard library only; each test is bounded in time and stops the server itself).
add_executable(server_tests server_unit_test.cpp telemetry_frame_test.cpp rt_workers_test.cpp)
target_link_libraries(server_tests PRIVATE haptics_server_lib GTest::gtest GTest::gtest_main)
target_compile_options(server_tests PRIVATE ${HAPTICS_WARNINGS})
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS server)

find_package(Python3 REQUIRED COMPONENTS Interpreter)
foreach(t api stream slow traversal sigterm awake)
  add_test(NAME server_${t}
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/server_test.py $<TARGET_FILE:haptic-server> ${t})
  set_tests_properties(server_${t} PROPERTIES TIMEOUT 180 LABELS server)
endforeach()
# server_awake judges the loop's skipped steps per second (at most 0.1 %): not beside
# another test's real-time loop (it failed with 0.7 % beside server_slow under ctest -j2).
set_tests_properties(server_awake PROPERTIES RUN_SERIAL TRUE)

# Binary telemetry decoded by an independent decoder (struct) against the JSON form of
# the same rows, and hostile format negotiation.
add_test(NAME server_stream_binary
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/stream_binary_test.py $<TARGET_FILE:haptic-server>)
set_tests_properties(server_stream_binary PROPERTIES TIMEOUT 120 LABELS server)

# Recordings on disk: every row up to the last flush after a SIGKILL; RSS flat over a
# long accelerated run.
foreach(t kill rss)
  add_test(NAME server_recording_file_${t}
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/recording_file_test.py $<TARGET_FILE:haptic-server> ${t})
  set_tests_properties(server_recording_file_${t} PROPERTIES TIMEOUT 120 LABELS server)
endforeach()
set_tests_properties(server_recording_file_rss PROPERTIES RUN_SERIAL TRUE)

# A short run of the load benchmark (the full one: build/server/haptic-load-bench).
add_test(NAME server_load_bench_short
         COMMAND $<TARGET_FILE:haptic-load-bench> --n 4 --seconds 1 --warmup 0.5)
set_tests_properties(server_load_bench_short PROPERTIES TIMEOUT 60 LABELS server)

# The Foxglove WebSocket protocol handler, without sockets.
add_executable(foxglove_protocol_tests foxglove_protocol_test.cpp foxglove_hub_test.cpp)
target_link_libraries(foxglove_protocol_tests PRIVATE haptics_foxglove_protocol GTest::gtest GTest::gtest_main)
target_compile_options(foxglove_protocol_tests PRIVATE ${HAPTICS_WARNINGS})
gtest_discover_tests(foxglove_protocol_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS server)

# Imitation through the HTTP API: memorize job -> model as the environment of a fresh
# experiment -> f_e within 5 % RMS of peak, for gel, sponge and steel.
add_test(NAME server_imitation
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/imitation_test.py $<TARGET_FILE:haptic-server>)
set_tests_properties(server_imitation PROPERTIES TIMEOUT 300 LABELS server)

# server/README.md's file table matches server/src (names and line counts).
add_test(NAME server_readme COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/readme_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(server_readme PROPERTIES TIMEOUT 30 LABELS server)

# Attacks as regression tests (tests/server/hardening_test.py): deep JSON, cross-site
# requests and DNS rebinding, a stalling experiment, a never-reading client, slowloris,
# WebSocket clients that answer pings (and ones of no use), a subscription flood, a job
# flood, the generated token, transfer codings and overflowing literals.
foreach(t depth crosssite stall memory slowloris websockets subscriptions jobs token http)
  add_test(NAME server_hardening_${t}
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/hardening_test.py $<TARGET_FILE:haptic-server> ${t})
  set_tests_properties(server_hardening_${t} PROPERTIES TIMEOUT 180 LABELS server)
endforeach()
# Timing and memory figures of one server: not beside another test's real-time loop.
set_tests_properties(server_hardening_stall server_hardening_memory PROPERTIES RUN_SERIAL TRUE)

# Parameter sweeps through the API: result = hapticsim sweep's JSON, progress, cancel,
# validation naming fields, the grid's cap (tests/server/sweep_test.py).
add_test(NAME server_sweep
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.py $<TARGET_FILE:haptic-server> $<TARGET_FILE:hapticsim>)
set_tests_properties(server_sweep PROPERTIES TIMEOUT 180 LABELS server)
