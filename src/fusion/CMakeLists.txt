target_sources(skewmag_objects PRIVATE mounting.cpp fusion.cpp detector.cpp gyro_aiding.cpp dipole_tracker.cpp)
