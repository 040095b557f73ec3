# libFuzzer targets for the readers of user files (scripts/fuzz.sh runs them on fuzz/corpus).
foreach(name world problems plan record npy weights)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE mpcmpnet)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
# The --params reader belongs to the planner registry.
add_executable(fuzz_params fuzz_params.cpp)
target_link_libraries(fuzz_params PRIVATE mpcmpnet_planning)
target_link_options(fuzz_params PRIVATE -fsanitize=fuzzer)
