find_package(GTest REQUIRED)
include(GoogleTest)
option(SKEWMAG_SANITIZED "The build runs under a sanitizer (tests that cannot run there are skipped)" OFF)

# One executable per concern: every test/*_test.cpp links GoogleTest and the
# library's internal view (static library + src/ headers).
file(GLOB SKEWMAG_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src IN LISTS SKEWMAG_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE skewmag_internal GTest::gtest GTest::gtest_main skewmag_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set(label core)
  if(name STREQUAL "threads_test")
    set(label threads)  # the tsan preset builds and runs only this label
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
    PROPERTIES ENVIRONMENT "SKEWMAG_SOURCE_DIR=${PROJECT_SOURCE_DIR}" LABELS ${label})
endforeach()
if(TARGET threads_test)
  find_package(Threads REQUIRED)
  target_link_libraries(threads_test PRIVATE Threads::Threads)
endif()
add_subdirectory(fuzz)

# The shared object's exports equal the header's SKEWMAG_API declarations.
add_test(NAME abi.exports COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_exports.sh
  $<TARGET_FILE:skewmag> ${PROJECT_SOURCE_DIR}/include)

# A plain C host that reaches the library only through dlopen + skewmag_get_api.
add_executable(dlopen_host_test dlopen_host_test.c)
target_include_directories(dlopen_host_test PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(dlopen_host_test PRIVATE ${CMAKE_DL_LIBS} m skewmag_warnings)
add_dependencies(dlopen_host_test skewmag)
add_test(NAME abi.dlopen COMMAND dlopen_host_test $<TARGET_SONAME_FILE:skewmag>)

# The stored ABI baseline (abidiff), the policy cases that show what the check
# passes and fails, and a host built against the frozen 1.0.0 headers: test/abi/.
add_subdirectory(abi)

if(NOT SKEWMAG_SANITIZED)
  # Install into a scratch prefix and build consumers against it.
  add_test(NAME package.install_consumer COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
endif()

if(TARGET skewmag_cli)
  add_test(NAME cli.replay_calibration COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/replay_calibration.sh
    $<TARGET_FILE:skewmag_cli> ${CMAKE_CURRENT_BINARY_DIR}/replay_calibration)
  add_test(NAME cli.replay_geomag COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/replay_geomag.sh
    $<TARGET_FILE:skewmag_cli> ${CMAKE_CURRENT_BINARY_DIR}/replay_geomag)
  set_tests_properties(cli.replay_geomag PROPERTIES SKIP_RETURN_CODE 77)
  add_test(NAME cli.replay_detection COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/replay_detection.sh
    $<TARGET_FILE:skewmag_cli> ${CMAKE_CURRENT_BINARY_DIR}/replay_detection)
  # Disturbance detection against the issue-9 targets on short runs of the
  # turntable scenarios (docs/detection.md): exit 3 when they are missed.
  add_test(NAME cli.bench_detection COMMAND skewmag_cli bench-detection --duration 40
    --scenario turntable-clean --scenario turntable-magnet --scenario magnet-pass --scenario ferromagnetic
    --check-tp 0.95 --check-fp 0.02 --check-each)
  set_tests_properties(cli.bench_detection PROPERTIES TIMEOUT 120)
  # The same with the calibration the library fits to a hand tumble of the
  # chips instead of their exact errors (docs/detection.md).
  add_test(NAME cli.bench_detection_fitted COMMAND skewmag_cli bench-detection --duration 40 --fitted-calibration
    --scenario turntable-clean --scenario turntable-magnet --scenario magnet-pass --scenario ferromagnetic
    --check-tp 0.95 --check-fp 0.02 --check-each)
  set_tests_properties(cli.bench_detection_fitted PROPERTIES TIMEOUT 120)
  # The corridor against the targets themselves, over seeds 1..15 (150 s
  # each, 3 s): the combined flag with the gyro, 96.2 % TP at 1.1 % FP
  # (docs/detection.md); without the gyro it is 89 % and fails. Under a
  # sanitizer (one run takes 70 s there) seed 1 alone, 95.5 / 0.05.
  if(SKEWMAG_SANITIZED)
    set(corridor_check --runs 1 --check-tp 0.93)
    set(corridor_timeout 300)
  else()
    set(corridor_check --runs 15 --check-tp 0.95)
    set(corridor_timeout 120)
  endif()
  add_test(NAME cli.bench_detection_corridor COMMAND skewmag_cli bench-detection --scenario corridor
    ${corridor_check} --check-detector combined+gyro --check-fp 0.02)
  set_tests_properties(cli.bench_detection_corridor PROPERTIES TIMEOUT ${corridor_timeout})
  # The corridor with stops (straight-line acceleration, docs/detection.md):
  # 94.9 % TP at 1.1 % FP on seeds 1..15; without the attitude filter's
  # acceleration gate the FP is 3.0 % and this fails. Not under a sanitizer
  # (the detector's memory use is the corridor test's there).
  if(NOT SKEWMAG_SANITIZED)
    add_test(NAME cli.bench_detection_stops COMMAND skewmag_cli bench-detection --scenario corridor-stops
      --runs 15 --check-detector combined+gyro --check-tp 0.94 --check-fp 0.02)
    set_tests_properties(cli.bench_detection_stops PROPERTIES TIMEOUT 120)
  endif()
endif()
