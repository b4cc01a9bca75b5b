target_sources(skewmag_objects PRIVATE mounting.cpp fusion.cpp)
