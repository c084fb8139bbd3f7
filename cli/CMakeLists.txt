add_executable(hapticsim hapticsim.cpp args.cpp sweep.cpp)
target_link_libraries(hapticsim PRIVATE haptics_core haptics_mcap)
target_compile_options(hapticsim PRIVATE ${HAPTICS_WARNINGS})
