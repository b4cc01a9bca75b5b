# sources of src/sim (see src/CMakeLists.txt)
