# Every bindings/<lang>/ with a CMakeLists.txt registers its build and tests
# with ctest (cargo --offline, pytest), against the library built here.
file(GLOB SKEWMAG_BINDING_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS SKEWMAG_BINDING_DIRS)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
