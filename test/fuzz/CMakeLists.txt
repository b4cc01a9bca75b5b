# Each test/fuzz/fuzz_<name>.cpp defines LLVMFuzzerTestOneInput. It becomes
#  - always: replay_<name>, a plain executable (corpus_replay_main.cpp) that
#    feeds every file of test/fuzz/corpus/<name>/ through the target, run by
#    ctest as a normal test;
#  - with SKEWMAG_FUZZ (clang): fuzz_<name>, a libFuzzer binary, run briefly
#    by ctest (label "fuzz") on a copy of the corpus.
add_custom_target(fuzzers)  # every libFuzzer binary (the fuzz preset builds this)
file(GLOB SKEWMAG_FUZZ_TARGETS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(SKEWMAG_FUZZ_SECONDS 20 CACHE STRING "Seconds each libFuzzer target runs under ctest")
foreach(src IN LISTS SKEWMAG_FUZZ_TARGETS)
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" name ${stem})
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  add_executable(replay_${name} ${src} corpus_replay_main.cpp)
  target_link_libraries(replay_${name} PRIVATE skewmag_internal skewmag_warnings)
  target_include_directories(replay_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME fuzz_replay.${name} COMMAND replay_${name} ${corpus})
  if(SKEWMAG_FUZZ)
    add_executable(fuzz_${name} ${src})
    add_dependencies(fuzzers fuzz_${name})
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(fuzz_${name} PRIVATE skewmag_internal)
    target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    add_test(NAME fuzz.${name}
      COMMAND ${CMAKE_COMMAND} -E env
        sh -c "rm -rf work && mkdir -p work && cp -r '${corpus}/.' work/ 2>/dev/null; exec '$<TARGET_FILE:fuzz_${name}>' -max_total_time=${SKEWMAG_FUZZ_SECONDS} -rss_limit_mb=2048 work"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz_${name}_run)
    file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz_${name}_run)
    set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz)
  endif()
endforeach()
