# The Python module `mpcmpnet` (pybind11 + NumPy), built for the Python 3 that CMake found
# (Debian's /usr/bin/python3 unless -DPython3_EXECUTABLE says otherwise).
pybind11_add_module(mpcmpnet_python module.cpp)
set_target_properties(mpcmpnet_python PROPERTIES OUTPUT_NAME mpcmpnet
                                                 LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(mpcmpnet_python PRIVATE mpcmpnet_planning mpcmpnet_warnings)
# Installed where Debian's python3 looks for system modules (PREFIX/lib/python3/dist-packages).
install(TARGETS mpcmpnet_python LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages)
