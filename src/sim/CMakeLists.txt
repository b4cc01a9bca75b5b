# The physics simulator and the analysis tools built on it (scenarios, the
# Table II benchmark, Allan deviation, SVG plots): C++ tooling for the CLI and
# the tests, not part of the C ABI.
add_library(skewmag_sim STATIC
  physics.cpp sensor_model.cpp motion.cpp scenario.cpp bench.cpp plot.cpp allan.cpp scenario_calibration.cpp
  bench_detection.cpp ahrs_baseline.cpp gradient_budget.cpp)
target_link_libraries(skewmag_sim PUBLIC skewmag_internal PRIVATE skewmag_warnings)

# test/CMakeLists.txt links tests with skewmag_internal only; the tests of
# this area (sim_*, dataset_*, replay_*, allan_*) also need skewmag_sim.
# Link them once every directory has been processed.
function(skewmag_sim_link_tests)
  if(NOT TARGET skewmag_sim)
    return()
  endif()
  get_property(targets DIRECTORY ${PROJECT_SOURCE_DIR}/test PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t IN LISTS targets)
    if(t MATCHES "^(sim_|dataset_|replay_|allan_)")
      target_link_libraries(${t} PRIVATE skewmag_sim)
    endif()
  endforeach()
endfunction()
if(SKEWMAG_BUILD_TESTS)
  cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL skewmag_sim_link_tests)
endif()
