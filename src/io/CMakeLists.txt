# The dataset reader/writer, the geometry file and replay/evaluation helpers
# (compiled into the library; see src/CMakeLists.txt).
target_sources(skewmag_objects PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/dataset.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/geometry.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/replay.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/row_writer.cpp)
