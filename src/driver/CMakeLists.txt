# sources of src/driver (see src/CMakeLists.txt): the AK8963 driver, its
# transports (Linux i2c-dev, MPU-9250 bypass, the register-level simulator)
# and the n-sensor acquisition.
target_sources(skewmag_objects PRIVATE
  ak8963.cpp
  acquisition.cpp
  linux_i2c.cpp
  mpu9250.cpp
  simbus.cpp
  turntable_field.cpp)

# The chain test also runs on the physics simulator (src/sim) when that
# library exists; linked once every directory has been processed.
function(skewmag_driver_link_chain_test)
  if(TARGET chain_test AND TARGET skewmag_sim AND EXISTS ${PROJECT_SOURCE_DIR}/src/sim/physics.hpp)
    target_link_libraries(chain_test PRIVATE skewmag_sim)
    target_compile_definitions(chain_test PRIVATE SKEWMAG_HAVE_SIM_PHYSICS=1)
  endif()
endfunction()
if(SKEWMAG_BUILD_TESTS)
  cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL skewmag_driver_link_chain_test)
endif()
