# python: `import tdaher`, a pybind11 module (_core) over the same C++ libraries, and the package
# around it (tdaher/*.py). In the build tree the package is assembled in build/python/tdaher
# (PYTHONPATH=build/python); the Debian package installs it into Python's dist-packages.
pybind11_add_module(tdaher_python MODULE src/module.cc)
set_target_properties(tdaher_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/tdaher)
target_link_libraries(tdaher_python PRIVATE tdaher::envs tdaher::experiment tdaher::plot tdaher_warnings)

set(TDAHER_PYTHON_SOURCES tdaher/__init__.py tdaher/_gymnasium.py)
foreach(f ${TDAHER_PYTHON_SOURCES})
  configure_file(${f} ${CMAKE_BINARY_DIR}/python/${f} COPYONLY)  # re-copied when it changes
endforeach()

# Debian's python3 looks in /usr/lib/python3/dist-packages for packages of any 3.x.
set(TDAHER_PYTHON_INSTALL_DIR lib/python3/dist-packages/tdaher CACHE STRING "Where the tdaher Python package is installed, below the prefix")
install(TARGETS tdaher_python LIBRARY DESTINATION ${TDAHER_PYTHON_INSTALL_DIR})
install(FILES ${TDAHER_PYTHON_SOURCES} DESTINATION ${TDAHER_PYTHON_INSTALL_DIR})
