# The World Magnetic Model (src/geomag): synthesis (wmm.cpp), the COF reader
# and its search path (cof.cpp), and a generated source holding the installed
# data-directory path and, when SKEWMAG_WMM_COF names a file, that file's
# text. The COF file itself is never part of the repository.
set(_skewmag_wmm_installed "${CMAKE_INSTALL_FULL_DATADIR}/skewmag/WMM.COF")
set(_skewmag_wmm_literal "nullptr")
set(_skewmag_wmm_origin "")
if(SKEWMAG_WMM_COF)
  set(_cof "${SKEWMAG_WMM_COF}")
  if(NOT IS_ABSOLUTE "${_cof}")
    get_filename_component(_cof "${_cof}" ABSOLUTE BASE_DIR "${PROJECT_SOURCE_DIR}")
  endif()
  if(NOT EXISTS "${_cof}" OR IS_DIRECTORY "${_cof}")
    message(FATAL_ERROR "SKEWMAG_WMM_COF: '${SKEWMAG_WMM_COF}' is not a file")
  endif()
  file(SIZE "${_cof}" _size)
  if(_size GREATER 60000)  # a raw string literal stays within every compiler's limit
    message(FATAL_ERROR "SKEWMAG_WMM_COF: '${_cof}' has ${_size} bytes; a WMM.COF has about 6000")
  endif()
  file(READ "${_cof}" _text)
  string(FIND "${_text}" ")skewmag_cof\"" _clash)
  if(NOT _clash EQUAL -1)
    message(FATAL_ERROR "SKEWMAG_WMM_COF: '${_cof}' cannot be embedded as a raw string")
  endif()
  set(_skewmag_wmm_literal "R\"skewmag_cof(${_text})skewmag_cof\"")
  set(_skewmag_wmm_origin "${_cof}")
  # Re-run the configuration when the embedded file changes.
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_cof}")
  install(FILES "${_cof}" DESTINATION ${CMAKE_INSTALL_DATADIR}/skewmag RENAME WMM.COF)
  message(STATUS "skewmag: embedding the WMM coefficients of ${_cof}")
endif()
# Both paths go into C string literals.
foreach(_v installed origin)
  string(REPLACE "\\" "\\\\" _s "${_skewmag_wmm_${_v}}")
  string(REPLACE "\"" "\\\"" _s "${_s}")
  string(TOUPPER ${_v} _V)
  set(SKEWMAG_WMM_${_V}_C "${_s}")
endforeach()
set(SKEWMAG_WMM_INSTALLED_PATH_C "${SKEWMAG_WMM_INSTALLED_C}")
set(SKEWMAG_WMM_EMBEDDED_ORIGIN_C "${SKEWMAG_WMM_ORIGIN_C}")
set(SKEWMAG_WMM_EMBEDDED_LITERAL "${_skewmag_wmm_literal}")
configure_file(embedded_cof.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_cof.cpp @ONLY)

target_sources(skewmag_objects PRIVATE wmm.cpp cof.cpp ${CMAKE_CURRENT_BINARY_DIR}/embedded_cof.cpp)
