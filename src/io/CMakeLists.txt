# sources of src/io (see src/CMakeLists.txt)
