# A downstream project built against the INSTALLED skewmag: find_package
# gives skewmag::skewmag (see test/install_consumer.cmake).
cmake_minimum_required(VERSION 3.25)
project(skewmag_consumer LANGUAGES C)
find_package(skewmag 1 REQUIRED CONFIG)
add_executable(consumer consumer.c)
target_link_libraries(consumer PRIVATE skewmag::skewmag m)
