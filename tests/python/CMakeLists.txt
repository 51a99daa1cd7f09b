# The Python module's tests (test_tdaher.py), run by Debian's python3 against the build tree's
# package and the tdaher binary.
if(TARGET tdaher_python)
  add_test(NAME PythonModule COMMAND ${Python3_EXECUTABLE} -m unittest -v test_tdaher
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(PythonModule PROPERTIES TIMEOUT 600 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;TDAHER_BINARY=$<TARGET_FILE:tdaher>;TDAHER_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()
