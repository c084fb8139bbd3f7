# The harnesses in two builds:
# - HAPTICS_FUZZ=ON (scripts/fuzz.sh, in build-fuzz/ with clang): libFuzzer harnesses;
#   the whole tree is compiled with -fsanitize=fuzzer-no-link,address,undefined.
# - the normal build: each harness linked with replay_main.cpp, and a CTest
#   (fuzz_replay_NAME) that replays its seeds (fuzz/seeds/NAME/), the findings kept
#   there included. It costs seconds, where a second, instrumented build of the tree
#   in every test run would cost minutes of CI.
set(harness_libs_config haptics_io)
set(harness_libs_model haptics_io)
set(harness_libs_router haptics_server_lib)
set(harness_libs_ws haptics_foxglove_protocol)
if(HAPTICS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HAPTICS_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14)")
  endif()
  foreach(name config model router ws)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE ${harness_libs_${name}})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endforeach()
elseif(HAPTICS_BUILD_TESTS)
  # fuzz_router includes <fuzzer/FuzzedDataProvider.h>, a header-only class that ships
  # with clang. The gcc build takes that one header from the installed clang into the
  # build tree (clang's include directory itself holds clang's own stddef.h and the
  # like, which gcc cannot read).
  file(GLOB provider_dirs /usr/lib/llvm-*/lib/clang/*/include)
  find_path(HAPTICS_FUZZED_DATA_PROVIDER_DIR fuzzer/FuzzedDataProvider.h PATHS ${provider_dirs} NO_DEFAULT_PATH)
  if(HAPTICS_FUZZED_DATA_PROVIDER_DIR)
    configure_file(${HAPTICS_FUZZED_DATA_PROVIDER_DIR}/fuzzer/FuzzedDataProvider.h
                   ${CMAKE_CURRENT_BINARY_DIR}/include/fuzzer/FuzzedDataProvider.h COPYONLY)
  endif()
  foreach(name config model router ws)
    if(name STREQUAL "router" AND NOT HAPTICS_FUZZED_DATA_PROVIDER_DIR)
      message(STATUS "fuzzer/FuzzedDataProvider.h not found (clang): no fuzz_replay_router")
      continue()
    endif()
    add_executable(fuzz_replay_${name} fuzz_${name}.cpp replay_main.cpp)
    target_link_libraries(fuzz_replay_${name} PRIVATE ${harness_libs_${name}})
    if(name STREQUAL "router")
      target_include_directories(fuzz_replay_${name} SYSTEM PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/include)
    endif()
    add_test(NAME fuzz_replay_${name} COMMAND fuzz_replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/seeds/${name})
    set_tests_properties(fuzz_replay_${name} PROPERTIES TIMEOUT 120 LABELS fuzz)
  endforeach()
endif()
