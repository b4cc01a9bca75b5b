// Linux i2c-dev transport (I2C_RDWR ioctl).
#pragma once

#include "skewmag/driver.h"

namespace skewmag::driver {

struct LinuxI2c {
  int fd = -1;
};

// Opens `path`; ERR_IO when it cannot be opened or is no plain-I²C adapter,
// ERR_UNSUPPORTED off Linux.
skewmag_status linux_i2c_open(const char* path, LinuxI2c* out);
void linux_i2c_close(LinuxI2c* bus);
void linux_i2c_transport(LinuxI2c* bus, skewmag_transport* out);

}  // namespace skewmag::driver
