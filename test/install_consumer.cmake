# Installs the build into a scratch prefix and builds two consumers against
# it: a CMake project (find_package(skewmag) -> skewmag::skewmag) and the same
# C file through pkg-config. Run with -DBUILD_DIR= -DSOURCE_DIR= -DWORK_DIR=.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endfunction()
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/test/consumer -B ${WORK_DIR}/cmake-consumer
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/cmake-consumer)
run(${WORK_DIR}/cmake-consumer/consumer)
# pkg-config: the .pc file is relocatable (prefix from ${pcfiledir}).
file(GLOB pcdir LIST_DIRECTORIES true ${prefix}/lib*/pkgconfig)
execute_process(COMMAND env PKG_CONFIG_PATH=${pcdir} pkg-config --cflags --libs skewmag
  OUTPUT_VARIABLE flags RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pkg-config does not know skewmag")
endif()
separate_arguments(flags)
run(cc -std=c11 ${SOURCE_DIR}/test/consumer/consumer.c ${flags} -lm -o ${WORK_DIR}/pc-consumer)
get_filename_component(libdir ${pcdir} DIRECTORY)
run(env LD_LIBRARY_PATH=${libdir} ${WORK_DIR}/pc-consumer)
