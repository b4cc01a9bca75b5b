#include "calibration/calibration_file.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "fusion/mounting.hpp"
#include "skewmag/skewmag.h"

namespace skewmag::calibration {

namespace {

constexpr const char* kMagic = "skewmag-calibration";

std::string_view trim(std::string_view s) {
  const char* ws = " \t\r\n\f\v";
  const auto b = s.find_first_not_of(ws);
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

// Splits on blanks into at most max_tokens views; returns the count, or
// max_tokens + 1 when there are more.
int split(std::string_view s, std::string_view* tokens, int max_tokens) {
  int n = 0;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    if (i >= s.size()) break;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    if (n == max_tokens) return max_tokens + 1;
    tokens[n++] = s.substr(i, j - i);
    i = j;
  }
  return n;
}

bool parse_double(std::string_view t, double* v) {
  const char* b = t.data();
  const char* e = t.data() + t.size();
  if (b != e && *b == '+') ++b;
  const auto r = std::from_chars(b, e, *v);
  return r.ec == std::errc() && r.ptr == e;
}

bool parse_int(std::string_view t, int* v) {
  const auto r = std::from_chars(t.data(), t.data() + t.size(), *v);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

std::string at(int line, const std::string& reason) {
  return "line " + std::to_string(line) + ": " + reason;
}

// Reads exactly `count` finite numbers from `value` for key `key`.
bool read_numbers(std::string_view key, std::string_view value, int count, double* out,
                  std::string* reason) {
  std::string_view tokens[9];
  const int n = split(value, tokens, count);
  if (n != count) {
    *reason = std::string(key) + " needs " + std::to_string(count) + " numbers, got " +
              (n > count ? "more" : std::to_string(n));
    return false;
  }
  for (int i = 0; i < count; ++i) {
    if (!parse_double(tokens[i], &out[i])) {
      *reason = std::string(key) + ": '" + std::string(tokens[i]) + "' is not a number";
      return false;
    }
    if (!std::isfinite(out[i])) {
      *reason = std::string(key) + ": value " + std::to_string(i + 1) + " is not finite";
      return false;
    }
  }
  return true;
}

Eigen::Matrix3d rowmajor(const double* v) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = v[3 * i + j];
  return m;
}

enum Key { kHardIron, kSoftIron, kMisalignment, kKeys };
const char* const kKeyNames[kKeys] = {"hard_iron_ut", "soft_iron", "misalignment"};

const char* check_soft_iron(const Eigen::Matrix3d& w) {
  if (!w.allFinite()) return "soft_iron is not finite";
  const double scale = w.cwiseAbs().maxCoeff();
  if (!((w - w.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale))
    return "soft_iron is not symmetric (the fit gives a symmetric positive-definite matrix)";
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(w);
  if (es.info() != Eigen::Success || !(es.eigenvalues()(0) > 1e-9 * scale))
    return "soft_iron is not positive definite";
  return nullptr;
}

}  // namespace

const char* check_sensor_calibration(const SensorCalibration& c) {
  if (!c.hard_iron_ut.allFinite()) return "hard_iron_ut is not finite";
  if (const char* why = check_soft_iron(c.soft_iron)) return why;
  if (!c.misalignment.allFinite()) return "misalignment is not finite";
  if (!skewmag::is_rotation(c.misalignment))
    return "misalignment is not a rotation (orthonormal within 1e-6, determinant +1)";
  return nullptr;
}

bool parse_calibration(std::string_view text, CalibrationSet* out, std::string* error) {
  CalibrationSet set;
  bool have_header = false;
  int line_no = 0;
  int sensors_line = 0;
  bool have_field = false;
  // The open block and where each of its keys was.
  int current = -1;
  int block_line[kFileMaxSensors] = {};
  int key_line[kKeys] = {};
  double values[kKeys][9];

  auto close_block = [&]() -> bool {
    if (current < 0) return true;
    for (int k = 0; k < kKeys; ++k)
      if (!key_line[k]) {
        *error = at(block_line[current], "sensor " + std::to_string(current) + " lacks " +
                                             kKeyNames[k]);
        return false;
      }
    SensorCalibration& c = set.sensor[current];
    c.hard_iron_ut = Eigen::Vector3d(values[kHardIron][0], values[kHardIron][1], values[kHardIron][2]);
    c.soft_iron = rowmajor(values[kSoftIron]);
    c.misalignment = rowmajor(values[kMisalignment]);
    if (const char* why = check_soft_iron(c.soft_iron)) {
      *error = at(key_line[kSoftIron], why);
      return false;
    }
    if (!skewmag::is_rotation(c.misalignment)) {
      *error = at(key_line[kMisalignment],
                  "misalignment is not a rotation (orthonormal within 1e-6, determinant +1)");
      return false;
    }
    current = -1;
    return true;
  };

  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    const std::string_view line = trim(text.substr(pos, eol - pos));
    pos = eol + 1;
    ++line_no;
    if (line.empty() || line.front() == '#') continue;
    if (!have_header) {
      std::string_view tokens[2];
      const int n = split(line, tokens, 2);
      if (n < 1 || tokens[0] != kMagic) {
        *error = at(line_no, "not a skewmag calibration file (expected 'skewmag-calibration 1')");
        return false;
      }
      int version = 0;
      if (n != 2 || !parse_int(tokens[1], &version)) {
        *error = at(line_no, "the header needs a version number ('skewmag-calibration 1')");
        return false;
      }
      if (version != kFileVersion) {
        *error = at(line_no, "unsupported version " + std::to_string(version) +
                                 " (this library reads version 1)");
        return false;
      }
      have_header = true;
    } else if (line.front() == '[') {
      if (!close_block()) return false;
      std::string_view tokens[3];
      const bool closed = line.back() == ']';
      const int n = closed ? split(trim(line.substr(1, line.size() - 2)), tokens, 2) : 0;
      int index = -1;
      if (!closed || n != 2 || tokens[0] != "sensor" || !parse_int(tokens[1], &index)) {
        *error = at(line_no, "a block header must read '[sensor K]'");
        return false;
      }
      if (!sensors_line) {
        *error = at(line_no, "'sensors = N' must come before the first block");
        return false;
      }
      if (index < 0 || index >= set.sensors) {
        *error = at(line_no, "sensor " + std::to_string(index) + " is out of range for sensors = " +
                                 std::to_string(set.sensors));
        return false;
      }
      if (block_line[index]) {
        *error = at(line_no, "sensor " + std::to_string(index) + " appears twice (first on line " +
                                 std::to_string(block_line[index]) + ")");
        return false;
      }
      current = index;
      block_line[index] = line_no;
      for (int& k : key_line) k = 0;
    } else {
      const auto eq = line.find('=');
      if (eq == std::string_view::npos) {
        *error = at(line_no, "expected 'key = value'");
        return false;
      }
      const std::string_view key = trim(line.substr(0, eq));
      const std::string_view value = trim(line.substr(eq + 1));
      std::string reason;
      if (current < 0) {
        if (key == "sensors") {
          int n = 0;
          if (sensors_line) {
            *error = at(line_no, "'sensors' given twice");
            return false;
          }
          if (!parse_int(value, &n) || n < 1 || n > kFileMaxSensors) {
            *error = at(line_no, "sensors must be an integer from 1 to " +
                                     std::to_string(kFileMaxSensors));
            return false;
          }
          set.sensors = n;
          sensors_line = line_no;
        } else if (key == "field_ut") {
          double f = 0.0;
          if (have_field) {
            *error = at(line_no, "'field_ut' given twice");
            return false;
          }
          if (!read_numbers(key, value, 1, &f, &reason)) {
            *error = at(line_no, reason);
            return false;
          }
          if (!(f > 0.0)) {
            *error = at(line_no, "field_ut must be positive");
            return false;
          }
          set.field_ut = f;
          have_field = true;
        } else {
          *error = at(line_no, "unknown key '" + std::string(key) +
                                   "' (before the blocks: sensors, field_ut)");
          return false;
        }
      } else {
        int k = 0;
        while (k < kKeys && key != kKeyNames[k]) ++k;
        if (k == kKeys) {
          *error = at(line_no, "unknown key '" + std::string(key) +
                                   "' (in a block: hard_iron_ut, soft_iron, misalignment)");
          return false;
        }
        if (key_line[k]) {
          *error = at(line_no, std::string(key) + " given twice in sensor " +
                                   std::to_string(current));
          return false;
        }
        if (!read_numbers(key, value, k == kHardIron ? 3 : 9, values[k], &reason)) {
          *error = at(line_no, reason);
          return false;
        }
        key_line[k] = line_no;
      }
    }
  }
  const int last = line_no > 0 ? line_no : 1;
  if (!have_header) {
    *error = at(last, "empty file (expected 'skewmag-calibration 1')");
    return false;
  }
  if (!close_block()) return false;
  if (!sensors_line) {
    *error = at(last, "'sensors = N' is missing");
    return false;
  }
  for (int k = 0; k < set.sensors; ++k)
    if (!block_line[k]) {
      *error = at(last, "sensor " + std::to_string(k) + " has no block (sensors = " +
                            std::to_string(set.sensors) + ")");
      return false;
    }
  *out = set;
  return true;
}

std::string format_calibration(const CalibrationSet& set, const std::string* comments) {
  std::string s;
  char buf[64];
  auto number = [&](double v) {
    std::snprintf(buf, sizeof buf, " %.17g", v);
    s += buf;
  };
  s += std::string(kMagic) + " " + std::to_string(kFileVersion) + "\n";
  s += std::string("# written by libskewmag ") + SKEWMAG_VERSION_STRING +
       "; calibrated = misalignment * soft_iron * (raw - hard_iron_ut), per sensor frame\n";
  s += "sensors = " + std::to_string(set.sensors) + "\n";
  if (set.field_ut > 0.0) {
    s += "field_ut =";
    number(set.field_ut);
    s += "\n";
  }
  for (int k = 0; k < set.sensors; ++k) {
    const SensorCalibration& c = set.sensor[k];
    s += "\n[sensor " + std::to_string(k) + "]\n";
    if (comments && !comments[k].empty()) {
      std::istringstream in(comments[k]);
      std::string l;
      while (std::getline(in, l)) s += "# " + l + "\n";
    }
    s += "hard_iron_ut =";
    for (int i = 0; i < 3; ++i) number(c.hard_iron_ut(i));
    s += "\nsoft_iron =";
    for (int i = 0; i < 9; ++i) number(c.soft_iron(i / 3, i % 3));
    s += "\nmisalignment =";
    for (int i = 0; i < 9; ++i) number(c.misalignment(i / 3, i % 3));
    s += "\n";
  }
  return s;
}

bool load_calibration_file(const std::string& path, CalibrationSet* out, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open";
    return false;
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) {
    *error = path + ": read error";
    return false;
  }
  std::string why;
  if (!parse_calibration(text.str(), out, &why)) {
    *error = path + ": " + why;
    return false;
  }
  return true;
}

bool save_calibration_file(const std::string& path, const CalibrationSet& set,
                           const std::string* comments, std::string* error) {
  if (set.sensors < 1 || set.sensors > kFileMaxSensors) {
    *error = path + ": sensor count out of range";
    return false;
  }
  for (int k = 0; k < set.sensors; ++k)
    if (const char* why = check_sensor_calibration(set.sensor[k])) {
      *error = path + ": sensor " + std::to_string(k) + ": " + why;
      return false;
    }
  const std::string text = format_calibration(set, comments);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    *error = path + ": cannot open for writing";
    return false;
  }
  out << text;
  out.close();
  if (!out) {
    *error = path + ": write error";
    return false;
  }
  return true;
}

}  // namespace skewmag::calibration
