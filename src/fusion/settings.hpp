// The fusion's settings as the engine sees them (validated by the C API).
#pragma once

namespace skewmag::fusion {

enum class Method { Raw, Kalman, Correlation, Dipole };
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
  // Since 1.1 (skewmag.h documents each).
  double position_m[kMaxSensors][3] = {};
  bool positions_known = false;  // some two sensors' positions differ
  double reference_field_ut = 0.0;  // 0: unknown
  double reference_inclination_deg = 0.0;
  bool detection = true;
  double detect_threshold = 1.0;
  double norm_tolerance_ut = 1.2;
  double dip_tolerance_deg = 1.75;
  double gradient_tolerance_ut = 0.7;
  double correlation_tolerance = 0.9;
  int detect_smoothing = 5;
  bool detect_gyro = true;
  double gyro_heading_tolerance_deg = 6.0;
  // Gyroscope aiding (stage 4, fusion/gyro_aiding.hpp; skewmag.h documents each).
  bool gyro_aiding = true;
  double gyro_noise_dps_rthz = 0.01;
  double gyro_bias_walk_dps_rts = 0.002;
  double gyro_bias_sigma_dps = 1.0;
  double gyro_mag_sigma_deg = 10.0;
};

// Per-sensor calibration (Eq. 7): c = misalignment · soft_iron · (m - hard_iron).
struct Calibration {
  double hard_iron[3] = {0, 0, 0};
  double soft_iron[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  double misalignment[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
};

}  // namespace skewmag::fusion
