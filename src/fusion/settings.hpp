// The fusion's settings as the engine sees them (validated by the C API).
#pragma once

namespace skewmag::fusion {

enum class Method { Raw, Kalman, Correlation };
enum class JointForm { Textbook, Printed };

constexpr int kMaxSensors = 8;

struct Settings {
  Method method = Method::Correlation;
  bool use_float = false;
  int sensors = 3;
  int window = 50;
  JointForm joint_form = JointForm::Textbook;
  double epsilon = 1e-6;
  double min_std = 1e-4;
  double declination_deg = 0.0;
  int raw_sensor = 0;
  double kalman_process_noise = 1e-3;
  double kalman_measurement_noise = 1e-2;
  double mounting[kMaxSensors][3][3] = {};
};

// Per-sensor calibration (Eq. 7): c = misalignment · soft_iron · (m - hard_iron).
struct Calibration {
  double hard_iron[3] = {0, 0, 0};
  double soft_iron[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  double misalignment[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
};

}  // namespace skewmag::fusion
