// Where a text input went wrong: a line number (1-based, 0 when the error is
// not about a line) and a one-line reason.
#pragma once

#include <cstdarg>
#include <cstddef>
#include <cstdio>

namespace skewmag::io {

struct ParseError {
  long line = 0;
  char message[256] = "";

  void set(long at_line, const char* fmt, ...) __attribute__((format(printf, 3, 4))) {
    line = at_line;
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
  }
};

}  // namespace skewmag::io
