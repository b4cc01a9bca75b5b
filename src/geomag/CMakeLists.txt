# sources of src/geomag (see src/CMakeLists.txt)
