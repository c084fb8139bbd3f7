cmake_minimum_required(VERSION 3.25)
project(haptic_impedance_lab VERSION 1.0.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Warnings are errors for project code only; third-party headers come in as SYSTEM.
set(HAPTICS_WARNINGS -Wall -Wextra -Werror)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)

# Instrumented builds of the whole tree (scripts/fuzz.sh, scripts/sanitize.sh), with clang.
option(HAPTICS_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang; ASan + UBSan everywhere)" OFF)
set(HAPTICS_SANITIZE "" CACHE STRING "Sanitizers for the whole tree, e.g. address,undefined or thread")
if(HAPTICS_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
elseif(HAPTICS_SANITIZE)
  add_compile_options(-fsanitize=${HAPTICS_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${HAPTICS_SANITIZE})
endif()

add_subdirectory(core)
add_subdirectory(cli)
add_subdirectory(server)

option(HAPTICS_BUILD_TESTS "Build unit tests" ON)
option(HAPTICS_BUILD_BENCHMARKS "Build benchmarks" ON)
if(HAPTICS_BUILD_TESTS)
  enable_testing()
endif()
add_subdirectory(fuzz)
if(HAPTICS_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(HAPTICS_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
