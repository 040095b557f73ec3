find_package(GTest REQUIRED)
include(GoogleTest)

# Core tests: no libtorch, no OMPL — fast to build, also run under ASan + UBSan in CI.
file(GLOB MPCMPNET_CORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(mpcmpnet_core_tests ${MPCMPNET_CORE_TEST_SOURCES})
target_link_libraries(mpcmpnet_core_tests PRIVATE mpcmpnet GTest::gtest GTest::gtest_main)
target_include_directories(mpcmpnet_core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(mpcmpnet_core_tests PRIVATE MPCMPNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(mpcmpnet_core_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

if(NOT MPCMPNET_CORE_ONLY)
  file(GLOB MPCMPNET_OMPL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ompl/test_*.cpp)
  if(MPCMPNET_OMPL_TEST_SOURCES AND TARGET mpcmpnet_ompl)
    add_executable(mpcmpnet_ompl_tests ${MPCMPNET_OMPL_TEST_SOURCES})
    target_link_libraries(mpcmpnet_ompl_tests PRIVATE mpcmpnet_planning GTest::gtest GTest::gtest_main)
    target_include_directories(mpcmpnet_ompl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    gtest_discover_tests(mpcmpnet_ompl_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
  file(GLOB MPCMPNET_NN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nn/test_*.cpp)
  if(MPCMPNET_NN_TEST_SOURCES AND TARGET mpcmpnet_nn)
    add_executable(mpcmpnet_nn_tests ${MPCMPNET_NN_TEST_SOURCES})
    target_link_libraries(mpcmpnet_nn_tests PRIVATE mpcmpnet_torch mpcmpnet_planning GTest::gtest
                                                    GTest::gtest_main)
    target_include_directories(mpcmpnet_nn_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(mpcmpnet_nn_tests PRIVATE MPCMPNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(mpcmpnet_nn_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 900)
  endif()
  # End-to-end CLI tests: exit codes, error lines, file formats.
  add_test(NAME cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh $<TARGET_FILE:mpcmpnet_cli>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_end_to_end PROPERTIES TIMEOUT 900)
  # Malformed and hostile input over every subcommand (issue list in the script's comments).
  add_test(NAME cli_robustness
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_robustness.sh $<TARGET_FILE:mpcmpnet_cli>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_robustness PROPERTIES TIMEOUT 900)
endif()

# mpcmpnet as a dependency: installed package (find_package, pkg-config) and add_subdirectory.
if(NOT MPCMPNET_CORE_ONLY AND NOT MPCMPNET_SANITIZE)
  add_test(NAME package_install_and_subdirectory
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/test_package.sh ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(package_install_and_subdirectory PROPERTIES TIMEOUT 1200 RUN_SERIAL TRUE)
endif()
# The Python module, with Debian's pytest, and the README's example.
if(TARGET mpcmpnet_python)
  add_test(NAME python_module COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                                      ${CMAKE_CURRENT_SOURCE_DIR}/python
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  add_test(NAME python_example COMMAND ${Python3_EXECUTABLE} examples/plan.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python_module python_example PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MPCMPNET_ROOT=${PROJECT_SOURCE_DIR};OPENBLAS_NUM_THREADS=1"
                       TIMEOUT 600)
endif()

