# The `eocal` Python module: build/python/eocal.*.so (PYTHONPATH=build/python), installed into
# lib/pythonX.Y/site-packages under the prefix (EOCAL_PYTHON_INSTALL_DIR).
# NO_EXTRAS: no link-time optimisation (a serial LTO link would slow the 2-core build).
pybind11_add_module(eocal_python MODULE NO_EXTRAS eocal_python.cc eocal_python_estimators.cc
  eocal_python_geometry.cc eocal_python_signatures.cc
  eocal_python_observations.cc eocal_python_tools.cc)
set_target_properties(eocal_python PROPERTIES OUTPUT_NAME eocal
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/python")
target_link_libraries(eocal_python PRIVATE eocal::eocal)
set(EOCAL_PYTHON_INSTALL_DIR
  "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
  CACHE STRING "Where `cmake --install` puts the Python module (relative to the prefix)")
install(TARGETS eocal_python LIBRARY DESTINATION "${EOCAL_PYTHON_INSTALL_DIR}")
# With a shared libeocal, the installed module finds it in the prefix's lib directory.
if(BUILD_SHARED_LIBS)
  file(RELATIVE_PATH EOCAL_PYTHON_TO_LIB "/prefix/${EOCAL_PYTHON_INSTALL_DIR}" "/prefix/${CMAKE_INSTALL_LIBDIR}")
  set_target_properties(eocal_python PROPERTIES INSTALL_RPATH "$ORIGIN/${EOCAL_PYTHON_TO_LIB}")
endif()
