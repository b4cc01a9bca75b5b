# Python binding: pytest against the library built here (cffi ABI mode, so
# nothing to build). CI uses Debian's /usr/bin/python3 (python3-cffi,
# python3-pytest) so the interpreter does not depend on the user's PATH;
# override with -DSKEWMAG_PYTHON=/path/to/python3 (needs cffi and pytest).
#
# Not registered when SKEWMAG_SANITIZED is ON: the instrumented library can
# only be loaded into a python that has the sanitizer runtime preloaded.
set(SKEWMAG_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with cffi and pytest for the binding tests")

if(SKEWMAG_SANITIZED)
  message(STATUS "bindings/python: pytest not registered in a sanitizer build (see docs/bindings.md)")
  return()
endif()
execute_process(COMMAND ${SKEWMAG_PYTHON} -c "import cffi, pytest"
  RESULT_VARIABLE _py_ok OUTPUT_QUIET ERROR_QUIET)
if(NOT _py_ok EQUAL 0)
  message(WARNING "bindings/python: ${SKEWMAG_PYTHON} lacks cffi or pytest (Debian: python3-cffi python3-pytest); Python binding tests not registered")
  return()
endif()

# -p no:cacheprovider and no bytecode: the tests leave the source tree alone.
add_test(NAME python_binding
  COMMAND ${SKEWMAG_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
set_tests_properties(python_binding PROPERTIES LABELS "bindings"
  ENVIRONMENT "SKEWMAG_LIBRARY=$<TARGET_FILE_DIR:skewmag>/$<TARGET_SONAME_FILE_NAME:skewmag>;CC=${CMAKE_C_COMPILER};PYTHONDONTWRITEBYTECODE=1")
