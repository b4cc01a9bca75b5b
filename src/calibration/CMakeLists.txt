# sources of src/calibration (see src/CMakeLists.txt)
