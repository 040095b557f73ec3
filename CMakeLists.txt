cmake_minimum_required(VERSION 3.25)
project(mpcmpnet VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(MPCMPNET_SANITIZE "Build with AddressSanitizer + UBSan" OFF)
option(MPCMPNET_CORE_ONLY "Build only the core library and its tests (no libtorch, no OMPL)" OFF)
option(MPCMPNET_BUILD_TESTS "Build the tests" ON)
option(MPCMPNET_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(MPCMPNET_FUZZ "Build the libFuzzer targets of fuzz/ (needs clang; use with MPCMPNET_CORE_ONLY)" OFF)

# -ffp-contract=off: no implicit FMA, so the same dynamics code gives bit-identical results in
# every translation unit (planners, steering and verify replay the same arithmetic).
add_compile_options(-Wall -Wextra -Wno-unused-parameter -ffp-contract=off)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O3 -march=x86-64-v3)
endif()
if(MPCMPNET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Without -march=x86-64-v3 the 32-byte lane vectors (core/simd.hpp) are passed in memory; GCC
  # notes the ABI change once per file, moot for inline header code.
  add_compile_options(-Wno-psabi)
endif()

if(MPCMPNET_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MPCMPNET_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  # Every object is instrumented for coverage and checked by ASan + UBSan; the fuzz targets
  # link libFuzzer's main (fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# The quadrotor worlds of the original study, embedded so `worlds generate` needs no data path.
file(READ ${CMAKE_SOURCE_DIR}/data/worlds/quadrotor_source.json MPCMPNET_QUAD_WORLDS)
configure_file(${CMAKE_SOURCE_DIR}/cmake/quadrotor_worlds_data.hpp.in
               ${CMAKE_BINARY_DIR}/generated/quadrotor_worlds_data.hpp @ONLY)

# ---- core library: systems, worlds, problems, propagation, plans, rendering (no torch) ----
file(GLOB_RECURSE MPCMPNET_CORE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/src/core/*.cpp ${CMAKE_SOURCE_DIR}/src/world/*.cpp
     ${CMAKE_SOURCE_DIR}/src/problems/*.cpp ${CMAKE_SOURCE_DIR}/src/plan/*.cpp
     ${CMAKE_SOURCE_DIR}/src/viz/*.cpp ${CMAKE_SOURCE_DIR}/src/planners/*.cpp
     ${CMAKE_SOURCE_DIR}/src/steer/*.cpp ${CMAKE_SOURCE_DIR}/src/bench/*.cpp
     ${CMAKE_SOURCE_DIR}/src/data/*.cpp)
add_library(mpcmpnet ${MPCMPNET_CORE_SOURCES})
target_include_directories(mpcmpnet PUBLIC ${CMAKE_SOURCE_DIR}/include
                                    PRIVATE ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(mpcmpnet PUBLIC nlohmann_json::nlohmann_json Threads::Threads)
find_package(nanoflann QUIET)
if(nanoflann_FOUND)
  target_link_libraries(mpcmpnet PUBLIC nanoflann::nanoflann)
endif()

if(NOT MPCMPNET_CORE_ONLY)
  # ---- OMPL baseline adapters (separate library: OMPL headers are heavy) ----
  file(GLOB MPCMPNET_OMPL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/ompl/*.cpp)
  if(MPCMPNET_OMPL_SOURCES)
    find_package(ompl REQUIRED)
    add_library(mpcmpnet_ompl ${MPCMPNET_OMPL_SOURCES})
    target_include_directories(mpcmpnet_ompl SYSTEM PUBLIC ${OMPL_INCLUDE_DIRS})
    target_link_libraries(mpcmpnet_ompl PUBLIC mpcmpnet ${OMPL_LIBRARIES})
  endif()
  # ---- networks (libtorch kept behind src/nn) ----
  file(GLOB MPCMPNET_NN_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/nn/*.cpp)
  if(MPCMPNET_NN_SOURCES)
    find_package(Torch REQUIRED)
    find_package(Eigen3 3.3 REQUIRED NO_MODULE)
    add_library(mpcmpnet_nn ${MPCMPNET_NN_SOURCES})
    target_link_libraries(mpcmpnet_nn PUBLIC mpcmpnet ${TORCH_LIBRARIES} PRIVATE Eigen3::Eigen)
    # Planning-time network inference (src/nn/inference.cpp): FMAs allowed, nothing there has
    # to match another translation unit bit for bit.
    set_source_files_properties(${CMAKE_SOURCE_DIR}/src/nn/inference.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=fast)
  endif()

  file(GLOB MPCMPNET_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/mpcmpnet/*.cpp)
  add_executable(mpcmpnet_cli ${MPCMPNET_APP_SOURCES})
  set_target_properties(mpcmpnet_cli PROPERTIES OUTPUT_NAME mpcmpnet)
  target_link_libraries(mpcmpnet_cli PRIVATE mpcmpnet CLI11::CLI11)
  if(TARGET mpcmpnet_ompl)
    target_link_libraries(mpcmpnet_cli PRIVATE mpcmpnet_ompl)
    target_compile_definitions(mpcmpnet_cli PRIVATE MPCMPNET_HAVE_OMPL=1)
  endif()
  if(TARGET mpcmpnet_nn)
    target_link_libraries(mpcmpnet_cli PRIVATE mpcmpnet_nn)
    target_compile_definitions(mpcmpnet_cli PRIVATE MPCMPNET_HAVE_NN=1)
  endif()
endif()

if(MPCMPNET_FUZZ)
  add_subdirectory(fuzz)
endif()
if(MPCMPNET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MPCMPNET_BUILD_BENCH AND NOT MPCMPNET_CORE_ONLY AND NOT MPCMPNET_SANITIZE)
  file(GLOB MPCMPNET_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
  if(MPCMPNET_BENCH_SOURCES)
    add_subdirectory(bench)
  endif()
endif()
