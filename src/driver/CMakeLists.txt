# sources of src/driver (see src/CMakeLists.txt)
