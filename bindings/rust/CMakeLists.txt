# Rust bindings: cargo tests against the library built here, the bindgen
# drift check and the cbindgen ABI guard. See docs/bindings.md.
#
# The drift check and the ABI guard read headers and compile C only, so they
# run in every build. `cargo test` loads libskewmag, which in a sanitizer
# build is ASan/TSan-instrumented and would need the sanitizer runtime
# preloaded into cargo's test binaries: it is not registered when
# SKEWMAG_SANITIZED is ON (the default preset covers it).
find_program(SKEWMAG_CARGO cargo HINTS $ENV{HOME}/.cargo/bin)
find_program(SKEWMAG_RUSTFMT rustfmt HINTS $ENV{HOME}/.cargo/bin)
find_program(SKEWMAG_BINDGEN bindgen)
find_program(SKEWMAG_CBINDGEN cbindgen)
# The ABI guard reuses the Python binding's header reader (cffi); Debian's
# python3 has python3-cffi. Shared with bindings/python.
set(SKEWMAG_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with cffi and pytest for the binding tests")

if(NOT SKEWMAG_CARGO OR NOT SKEWMAG_RUSTFMT OR NOT SKEWMAG_BINDGEN OR NOT SKEWMAG_CBINDGEN)
  message(WARNING "bindings/rust: cargo, rustfmt, bindgen or cbindgen not found; Rust binding tests not registered")
  return()
endif()
get_filename_component(_rust_bin_dir ${SKEWMAG_RUSTFMT} DIRECTORY)

add_test(NAME rust_bindgen_drift
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/regenerate.sh --check)
set_tests_properties(rust_bindgen_drift PROPERTIES LABELS "bindings"
  ENVIRONMENT "BINDGEN=${SKEWMAG_BINDGEN};CC=${CMAKE_C_COMPILER};PATH=${_rust_bin_dir}:$ENV{PATH}")

execute_process(COMMAND ${SKEWMAG_PYTHON} -c "import cffi"
  RESULT_VARIABLE _guard_py_ok OUTPUT_QUIET ERROR_QUIET)
if(NOT _guard_py_ok EQUAL 0)
  message(WARNING "bindings/rust: ${SKEWMAG_PYTHON} lacks cffi (Debian: python3-cffi); ABI guard not registered")
else()
  add_test(NAME rust_cbindgen_abi_guard
    COMMAND ${SKEWMAG_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/abi_guard/check.py)
  add_test(NAME rust_cbindgen_abi_guard_bites
    COMMAND ${SKEWMAG_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/abi_guard/check.py --self-test)
  set_tests_properties(rust_cbindgen_abi_guard rust_cbindgen_abi_guard_bites PROPERTIES LABELS "bindings"
    ENVIRONMENT "CBINDGEN=${SKEWMAG_CBINDGEN};CC=${CMAKE_C_COMPILER};PYTHONDONTWRITEBYTECODE=1")
endif()

if(SKEWMAG_SANITIZED)
  message(STATUS "bindings/rust: cargo tests not registered in a sanitizer build (see docs/bindings.md)")
  return()
endif()

# --locked: Cargo.lock is committed and has no third-party crate; a test
# that would rewrite it (or reach for a registry) fails instead.
add_test(NAME rust_cargo_test
  COMMAND ${SKEWMAG_CARGO} test --offline --locked
          --manifest-path ${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml)
set_tests_properties(rust_cargo_test PROPERTIES LABELS "bindings" TIMEOUT 900
  ENVIRONMENT "SKEWMAG_LIB_DIR=$<TARGET_FILE_DIR:skewmag>;LD_LIBRARY_PATH=$<TARGET_FILE_DIR:skewmag>;CARGO_TARGET_DIR=${CMAKE_CURRENT_BINARY_DIR}/target;RUSTFLAGS=-D warnings;PATH=${_rust_bin_dir}:$ENV{PATH}")
