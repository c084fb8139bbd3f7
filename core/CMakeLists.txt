# core: two libraries.
#   haptics_sim  the simulation: plain value types and pure computation (plants, observers,
#                controller, environments, operator, SMNN, RLS, the experiment loop,
#                memorization). No JSON, files, threads, sockets or logging.
#   haptics_io   its I/O: the strict JSON reader, the config loader and writer, model
#                files, telemetry CSV/JSON, the reproduction report, and sweeps (their
#                JSON/CSV documents and the pool of threads that runs their points;
#                the grid, shard and cover logic is plain computation in haptics_sim).
# haptics_core is both, for programs that want the whole core.
set(HAPTICS_DEFAULT_CONFIG_FILE ${PROJECT_SOURCE_DIR}/config/default.json)
set(HAPTICS_PAPER_CONFIG_FILE ${PROJECT_SOURCE_DIR}/config/paper-exact.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${HAPTICS_DEFAULT_CONFIG_FILE} ${HAPTICS_PAPER_CONFIG_FILE})
file(READ ${HAPTICS_DEFAULT_CONFIG_FILE} HAPTICS_DEFAULT_CONFIG)
file(READ ${HAPTICS_PAPER_CONFIG_FILE} HAPTICS_PAPER_CONFIG)
configure_file(src/default_config.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp @ONLY)

add_library(haptics_sim
  src/check.cpp
  src/environment.cpp
  src/experiment.cpp
  src/hunt_crossley.cpp
  src/memorize.cpp
  src/observer.cpp
  src/operator.cpp
  src/rls.cpp
  src/score.cpp
  src/smnn.cpp
  src/smnn_kernel.cpp
  src/sweep_grid.cpp
)
target_include_directories(haptics_sim PUBLIC include)
# no_json/ shadows nlohmann's headers with an #error for this library's own sources.
target_include_directories(haptics_sim BEFORE PRIVATE no_json)
target_link_libraries(haptics_sim PUBLIC Eigen3::Eigen)
# errno is never read after a math call here: without it, sqrt is one instruction and
# no results change (full-rate `hapticsim run` CSVs byte-identical; 2091 -> 2076
# instructions per step).
target_compile_options(haptics_sim PRIVATE ${HAPTICS_WARNINGS} -fno-math-errno)
# Link-time optimization of the simulation (GCC): where a program links with
# haptics_link_optimized(), the step's calls across these sources (SMNN, RLS, observers,
# environment, operator) are inlined and specialized at link time. The objects are fat:
# programs linked without it (the unit tests) run the same sources compiled as usual.
# Neither changes a result: the build has no FMA and no fast-math, so every operation
# rounds as written (full-rate `hapticsim run` CSVs of nine configurations identical;
# CTest lto_bit_identical compares hapticsim with hapticsim-no-lto).
option(HAPTICS_LTO "Link-time optimization of the simulation in hapticsim, haptic-server and the benchmarks" ON)
set(HAPTICS_LTO_ACTIVE OFF)
if(HAPTICS_LTO AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND NOT HAPTICS_FUZZ AND NOT HAPTICS_SANITIZE)
  set(HAPTICS_LTO_ACTIVE ON)
  target_compile_options(haptics_sim PRIVATE -flto=auto -ffat-lto-objects)
endif()
set(HAPTICS_LTO_ACTIVE ${HAPTICS_LTO_ACTIVE} PARENT_SCOPE)
function(haptics_link_optimized target)
  if(HAPTICS_LTO_ACTIVE)
    target_link_options(${target} PRIVATE -flto=auto)
  endif()
endfunction()
# The SMNN kernels' four-lane vectors never cross a non-inlined call, so the compilers'
# note that passing them by value differs between AVX and SSE builds does not apply.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(src/smnn_kernel.cpp PROPERTIES COMPILE_OPTIONS -Wno-psabi)
endif()

add_library(haptics_io
  src/config.cpp
  src/json_reader.cpp
  src/model_file.cpp
  src/paper_figures.cpp
  src/report.cpp
  src/sweep.cpp
  src/telemetry.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp
)
target_include_directories(haptics_io PUBLIC include)
target_link_libraries(haptics_io PUBLIC haptics_sim nlohmann_json::nlohmann_json)
target_compile_options(haptics_io PRIVATE ${HAPTICS_WARNINGS})

add_library(haptics_core INTERFACE)
target_link_libraries(haptics_core INTERFACE haptics_sim haptics_io)

# MCAP recordings (the file format's writer and the telemetry channel on it): zstd
# compresses the chunks, zlib computes the CRC32s.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET GLOBAL libzstd)
find_package(ZLIB REQUIRED)
add_library(haptics_mcap src/mcap_writer.cpp src/telemetry_mcap.cpp)
target_include_directories(haptics_mcap PUBLIC include)
target_link_libraries(haptics_mcap PUBLIC haptics_io PRIVATE PkgConfig::ZSTD ZLIB::ZLIB)
target_compile_definitions(haptics_mcap PRIVATE HAPTICS_VERSION="${PROJECT_VERSION}")
target_compile_options(haptics_mcap PRIVATE ${HAPTICS_WARNINGS})
