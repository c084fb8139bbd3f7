add_executable(hapticsim hapticsim.cpp)
target_link_libraries(hapticsim PRIVATE haptics_core)
target_compile_options(hapticsim PRIVATE ${HAPTICS_WARNINGS})
