cmake_minimum_required(VERSION 3.25)
project(mpcmpnet VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Near-optimal kinodynamic motion planning with learned samplers (MPC-MPNet)")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
endif()

option(MPCMPNET_SANITIZE "Build with AddressSanitizer + UBSan" OFF)
option(MPCMPNET_CORE_ONLY "Build only the core library and its tests (no libtorch, no OMPL)" OFF)
option(MPCMPNET_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(MPCMPNET_BUILD_BENCH "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(MPCMPNET_BUILD_CLI "Build the mpcmpnet command line" ON)
option(MPCMPNET_PYTHON "Build the Python module (pybind11, NumPy) when they are found" ON)
option(MPCMPNET_FUZZ "Build the libFuzzer targets of fuzz/ (needs clang; use with MPCMPNET_CORE_ONLY)" OFF)
# The SIMD level is part of the library's interface: its headers hold the hot loops (dynamics,
# lanes of four rollouts), so a program that includes them is compiled with the same -march.
# Empty = the compiler's portable default; scripts/setup.sh builds with x86-64-v3 (AVX2, FMA).
set(MPCMPNET_MARCH "" CACHE STRING "-march for the library and its users (e.g. x86-64-v3, native; empty = portable)")

set(MPCMPNET_INCLUDE_SUBDIR "mpcmpnet-${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}")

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
find_package(nanoflann REQUIRED)
find_package(Threads REQUIRED)

# Our own targets' warnings (not passed on to users of the library).
add_library(mpcmpnet_warnings INTERFACE)
target_compile_options(mpcmpnet_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)

# Flags every user of the headers needs: -ffp-contract=off (no implicit FMA, so the same
# dynamics code gives bit-identical results in every translation unit: planners, steering and
# verify replay the same arithmetic) and the SIMD level.
function(mpcmpnet_library target export_name)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_compile_options(${target} PUBLIC -ffp-contract=off)
  if(MPCMPNET_MARCH)
    target_compile_options(${target} PUBLIC -march=${MPCMPNET_MARCH})
  endif()
  target_link_libraries(${target} PRIVATE $<BUILD_INTERFACE:mpcmpnet_warnings>)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name} CXX_EXTENSIONS OFF
                                             POSITION_INDEPENDENT_CODE ON)
  add_library(mpcmpnet::${export_name} ALIAS ${target})
endfunction()

# The original study's worlds (data/worlds/<system>_source.json), embedded so `worlds generate`
# needs no data path.
file(GLOB MPCMPNET_STUDY_WORLD_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/data/worlds/*_source.json)
set(MPCMPNET_STUDY_WORLDS "")
foreach(f IN LISTS MPCMPNET_STUDY_WORLD_FILES)
  file(READ ${f} json)
  string(APPEND MPCMPNET_STUDY_WORLDS "R\"MPCMPNETJSON(${json})MPCMPNETJSON\",\n")
endforeach()
configure_file(${PROJECT_SOURCE_DIR}/cmake/original_study_worlds_data.hpp.in
               ${PROJECT_BINARY_DIR}/generated/original_study_worlds_data.hpp @ONLY)
# The per-system presets (planners/presets.hpp), embedded: tuning is data, and the library needs
# no data path to plan with it.
file(GLOB MPCMPNET_PRESET_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/models/presets/*.json)
set(MPCMPNET_PRESETS "")
foreach(preset ${MPCMPNET_PRESET_FILES})
  get_filename_component(preset_name ${preset} NAME_WE)
  file(READ ${preset} preset_text)
  string(APPEND MPCMPNET_PRESETS "    {\"${preset_name}\", R\"MPCMPNETJSON(${preset_text})MPCMPNETJSON\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${preset})
endforeach()
configure_file(${PROJECT_SOURCE_DIR}/cmake/presets_data.hpp.in
               ${PROJECT_BINARY_DIR}/generated/presets_data.hpp @ONLY)
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in
               ${PROJECT_BINARY_DIR}/include/mpcmpnet/version.hpp @ONLY)

# ---- core library (mpcmpnet::core): systems, worlds, problems, propagation, SST, steering,
# plans, rendering, data, bench (no libtorch, no OMPL) ----
file(GLOB_RECURSE MPCMPNET_CORE_SOURCES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/core/*.cpp ${PROJECT_SOURCE_DIR}/src/world/*.cpp
     ${PROJECT_SOURCE_DIR}/src/problems/*.cpp ${PROJECT_SOURCE_DIR}/src/plan/*.cpp
     ${PROJECT_SOURCE_DIR}/src/viz/*.cpp ${PROJECT_SOURCE_DIR}/src/planners/*.cpp
     ${PROJECT_SOURCE_DIR}/src/steer/*.cpp ${PROJECT_SOURCE_DIR}/src/bench/*.cpp
     ${PROJECT_SOURCE_DIR}/src/data/*.cpp)
add_library(mpcmpnet ${MPCMPNET_CORE_SOURCES})
mpcmpnet_library(mpcmpnet core)
target_include_directories(mpcmpnet PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                           $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
                                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/${MPCMPNET_INCLUDE_SUBDIR}>
                                    PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(mpcmpnet PUBLIC nlohmann_json::nlohmann_json nanoflann::nanoflann
                                      Threads::Threads)
set(MPCMPNET_EXPORTED mpcmpnet)

if(NOT MPCMPNET_CORE_ONLY)
  # ---- OMPL baseline adapters (mpcmpnet::ompl; separate library: OMPL headers are heavy) ----
  file(GLOB MPCMPNET_OMPL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ompl/*.cpp)
  if(MPCMPNET_OMPL_SOURCES)
    find_package(ompl REQUIRED)
    add_library(mpcmpnet_ompl ${MPCMPNET_OMPL_SOURCES})
    mpcmpnet_library(mpcmpnet_ompl ompl)
    target_include_directories(mpcmpnet_ompl SYSTEM PUBLIC ${OMPL_INCLUDE_DIRS})
    target_link_libraries(mpcmpnet_ompl PUBLIC mpcmpnet ${OMPL_LIBRARIES})
    list(APPEND MPCMPNET_EXPORTED mpcmpnet_ompl)
  endif()
  # ---- networks (mpcmpnet::nn): model files and planning inference, without libtorch ----
  file(GLOB MPCMPNET_NN_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/nn/*.cpp)
  if(MPCMPNET_NN_SOURCES)
    find_package(Eigen3 3.3 REQUIRED NO_MODULE)
    add_library(mpcmpnet_nn ${MPCMPNET_NN_SOURCES})
    mpcmpnet_library(mpcmpnet_nn nn)
    target_link_libraries(mpcmpnet_nn PUBLIC mpcmpnet PRIVATE $<BUILD_INTERFACE:Eigen3::Eigen>)
    # Planning-time network inference (src/nn/inference.cpp): FMAs allowed, nothing there has
    # to match another translation unit bit for bit.
    set_source_files_properties(${PROJECT_SOURCE_DIR}/src/nn/inference.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=fast)
    list(APPEND MPCMPNET_EXPORTED mpcmpnet_nn)
    # ---- libtorch's side (mpcmpnet::torch): training, TorchScript, weights.pt ----
    file(GLOB MPCMPNET_TORCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/nn/torch/*.cpp)
    find_package(Torch REQUIRED)
    add_library(mpcmpnet_torch ${MPCMPNET_TORCH_SOURCES})
    mpcmpnet_library(mpcmpnet_torch torch)
    target_link_libraries(mpcmpnet_torch PUBLIC mpcmpnet_nn ${TORCH_LIBRARIES})
    list(APPEND MPCMPNET_EXPORTED mpcmpnet_torch)
  endif()
endif()

# ---- the planner registry (mpcmpnet::mpcmpnet): every planner by name, with whatever the build
# has (learned planners with libtorch, OMPL's with OMPL); what the CLI and Python call ----
add_library(mpcmpnet_planning ${PROJECT_SOURCE_DIR}/src/planning/planning.cpp)
mpcmpnet_library(mpcmpnet_planning mpcmpnet)
target_link_libraries(mpcmpnet_planning PUBLIC mpcmpnet)
if(TARGET mpcmpnet_ompl)
  # MPC-MPNet as an ompl::base::Planner (ompl/mpnet_planner.hpp) lives with the registry it calls.
  target_sources(mpcmpnet_planning PRIVATE ${PROJECT_SOURCE_DIR}/src/planning/ompl_planner.cpp)
  target_link_libraries(mpcmpnet_planning PUBLIC mpcmpnet_ompl)
  target_compile_definitions(mpcmpnet_planning PUBLIC MPCMPNET_HAVE_OMPL=1)
endif()
if(TARGET mpcmpnet_nn)
  target_link_libraries(mpcmpnet_planning PUBLIC mpcmpnet_nn)
  target_compile_definitions(mpcmpnet_planning PUBLIC MPCMPNET_HAVE_NN=1)
endif()
list(APPEND MPCMPNET_EXPORTED mpcmpnet_planning)

if(MPCMPNET_BUILD_CLI)
  # Two programs from one set of commands: `mpcmpnet` without libtorch (it starts in
  # milliseconds and hands train/export to the other) and `mpcmpnet-torch` with it.
  find_package(CLI11 REQUIRED)
  file(GLOB MPCMPNET_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/apps/mpcmpnet/*.cpp)
  set(MPCMPNET_TORCH_APP_SOURCES ${PROJECT_SOURCE_DIR}/apps/mpcmpnet/cmd_train.cpp
                                 ${PROJECT_SOURCE_DIR}/apps/mpcmpnet/cmd_export.cpp)
  set(MPCMPNET_FORWARD_APP_SOURCE ${PROJECT_SOURCE_DIR}/apps/mpcmpnet/cmd_forward.cpp)
  list(REMOVE_ITEM MPCMPNET_APP_SOURCES ${MPCMPNET_TORCH_APP_SOURCES} ${MPCMPNET_FORWARD_APP_SOURCE})
  # The commands both programs have, compiled once.
  add_library(mpcmpnet_cli_commands OBJECT ${MPCMPNET_APP_SOURCES})
  target_link_libraries(mpcmpnet_cli_commands PUBLIC mpcmpnet_planning CLI11::CLI11
                                              PRIVATE mpcmpnet_warnings)
  add_executable(mpcmpnet_cli ${MPCMPNET_FORWARD_APP_SOURCE})
  set_target_properties(mpcmpnet_cli PROPERTIES OUTPUT_NAME mpcmpnet)
  target_link_libraries(mpcmpnet_cli PRIVATE mpcmpnet_cli_commands mpcmpnet_warnings)
  if(TARGET mpcmpnet_torch)
    add_executable(mpcmpnet_torch_cli ${MPCMPNET_TORCH_APP_SOURCES})
    set_target_properties(mpcmpnet_torch_cli PROPERTIES OUTPUT_NAME mpcmpnet-torch)
    target_link_libraries(mpcmpnet_torch_cli PRIVATE mpcmpnet_cli_commands mpcmpnet_torch
                                                     mpcmpnet_warnings)
    add_dependencies(mpcmpnet_cli mpcmpnet_torch_cli)  # `mpcmpnet train` runs it
  endif()
endif()

if(MPCMPNET_PYTHON AND NOT MPCMPNET_CORE_ONLY AND NOT MPCMPNET_SANITIZE AND NOT MPCMPNET_FUZZ)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)  # Debian's, with python3-numpy and python3-pytest
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG QUIET)
  if(Python3_FOUND AND pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "mpcmpnet: no pybind11 or Python 3 headers, so no Python module (scripts/setup.sh installs them)")
  endif()
endif()

# ---- install: libraries, headers (versioned folder), CLI, shipped models, CMake package,
# pkg-config file ----
install(TARGETS ${MPCMPNET_EXPORTED} EXPORT mpcmpnetTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/mpcmpnet ${PROJECT_BINARY_DIR}/include/mpcmpnet
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/${MPCMPNET_INCLUDE_SUBDIR})
if(TARGET mpcmpnet_cli)
  install(TARGETS mpcmpnet_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
if(TARGET mpcmpnet_torch_cli)
  install(TARGETS mpcmpnet_torch_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/mpcmpnet/models
        PATTERN "candidates" EXCLUDE PATTERN "checkpoint.pt" EXCLUDE)
set(MPCMPNET_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/mpcmpnet)
install(EXPORT mpcmpnetTargets NAMESPACE mpcmpnet:: DESTINATION ${MPCMPNET_CMAKE_DIR})
if(TARGET mpcmpnet_ompl)
  set(MPCMPNET_WITH_OMPL ON)
endif()
if(TARGET mpcmpnet_nn)
  set(MPCMPNET_WITH_NN ON)
endif()
if(TARGET mpcmpnet_torch)
  set(MPCMPNET_WITH_TORCH ON)
endif()
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/mpcmpnetConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/mpcmpnetConfig.cmake
                              INSTALL_DESTINATION ${MPCMPNET_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mpcmpnetConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mpcmpnetConfig.cmake
              ${PROJECT_BINARY_DIR}/mpcmpnetConfigVersion.cmake
        DESTINATION ${MPCMPNET_CMAKE_DIR})
set(MPCMPNET_PC_CFLAGS "-ffp-contract=off")
if(MPCMPNET_MARCH)
  string(APPEND MPCMPNET_PC_CFLAGS " -march=${MPCMPNET_MARCH}")
endif()
configure_file(${PROJECT_SOURCE_DIR}/cmake/mpcmpnet.pc.in ${PROJECT_BINARY_DIR}/mpcmpnet.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/mpcmpnet.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

if(MPCMPNET_FUZZ)
  add_subdirectory(fuzz)
endif()
if(MPCMPNET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MPCMPNET_BUILD_BENCH AND NOT MPCMPNET_CORE_ONLY AND NOT MPCMPNET_SANITIZE)
  file(GLOB MPCMPNET_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
  if(MPCMPNET_BENCH_SOURCES)
    add_subdirectory(bench)
  endif()
endif()
