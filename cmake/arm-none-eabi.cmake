# Cross-compiling for a Cortex-M4F with Debian's gcc-arm-none-eabi, newlib
# (libnewlib-arm-none-eabi) and libstdc++-arm-none-eabi-newlib:
#   cmake --preset cortex-m4f && cmake --build --preset cortex-m4f
# Bare metal (CMAKE_SYSTEM_NAME Generic): the top-level project then builds
# only examples/firmware. No exceptions, no RTTI, no heap, no iostreams.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR cortex-m4)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "size utility of the toolchain")
set(CMAKE_NM arm-none-eabi-nm CACHE FILEPATH "nm of the toolchain")
# Compiler checks cannot link an executable without a start-up file.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(SKEWMAG_MCU_FLAGS "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16")
# -fno-math-errno lets sqrtf be the VSQRT instruction; sections for --gc-sections.
set(CMAKE_C_FLAGS_INIT "${SKEWMAG_MCU_FLAGS} -ffunction-sections -fdata-sections -fno-math-errno")
set(CMAKE_CXX_FLAGS_INIT
    "${SKEWMAG_MCU_FLAGS} -ffunction-sections -fdata-sections -fno-math-errno -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
# nano.specs: newlib-nano; no nosys.specs, so nothing can quietly bring in
# _sbrk (malloc's back end) and friends.
set(CMAKE_EXE_LINKER_FLAGS_INIT "${SKEWMAG_MCU_FLAGS} --specs=nano.specs -nostartfiles -Wl,--gc-sections")

# Programs run on the host; libraries and headers come from the toolchain,
# except header-only packages (Eigen), which are target-independent.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
