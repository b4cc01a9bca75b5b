# The embedded.cortex_m4f test: configure and build the firmware with the
# cross toolchain, as the cortex-m4f preset does. The build's POST_BUILD step
# and the explicit check target (firmware_check.cmake) print the sizes and
# fail on malloc or over budget.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${BUILD_DIR}
    -DCMAKE_TOOLCHAIN_FILE=${SOURCE_DIR}/cmake/arm-none-eabi.cmake -DCMAKE_BUILD_TYPE=MinSizeRel
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the Cortex-M4F build failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BUILD_DIR} -j2 RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the Cortex-M4F firmware failed (see above)")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BUILD_DIR} --target skewmag_firmware_check RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the firmware image failed its size / no-heap check (see above)")
endif()
