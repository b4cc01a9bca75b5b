# Calibration: ellipsoid fit, alignment (streaming, allocation-free) and the
# calibration file (tooling; allocates).
target_sources(skewmag_objects PRIVATE
  ellipsoid_fit.cpp
  alignment.cpp
  calibrator.cpp
  calibration_file.cpp)
