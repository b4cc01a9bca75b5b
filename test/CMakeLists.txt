find_package(GTest REQUIRED)
include(GoogleTest)
option(SKEWMAG_SANITIZED "The build runs under a sanitizer (skips malloc interposition)" OFF)

# One executable per concern: every test/*_test.cpp links GoogleTest and the
# library's internal view (static library + src/ headers).
file(GLOB SKEWMAG_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src IN LISTS SKEWMAG_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  if(SKEWMAG_SANITIZED AND name STREQUAL "alloc_test")
    continue()  # ASan/TSan own malloc; interposing it there is not possible
  endif()
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE skewmag_internal GTest::gtest GTest::gtest_main skewmag_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
    PROPERTIES ENVIRONMENT "SKEWMAG_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
if(TARGET threads_test)
  find_package(Threads REQUIRED)
  target_link_libraries(threads_test PRIVATE Threads::Threads)
endif()
add_subdirectory(fuzz)
