cmake_minimum_required(VERSION 3.25)
project(plan_one_subdir CXX)
set(MPCMPNET_CORE_ONLY ON)  # the torch-free build: fast, and all a small tool needs
add_subdirectory(${MPCMPNET_ROOT} mpcmpnet EXCLUDE_FROM_ALL)
add_executable(plan_one ../downstream/main.cpp)
target_link_libraries(plan_one PRIVATE mpcmpnet::mpcmpnet)
