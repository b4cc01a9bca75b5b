/*
 * skewmag — heading from skewed-redundant magnetometers.
 *
 * This header is the library's contract and its manual. It is plain C11.
 *
 * What the library does
 *   n (2..SKEWMAG_MAX_SENSORS) three-axis magnetometers are mounted skewed on
 *   one platform. Each update takes one *sample set* (one field vector per
 *   sensor, in that sensor's own frame), calibrates each sensor, rotates it
 *   into the platform frame and fuses the sensors into one field vector and a
 *   heading. The default method is the correlation fusion of Karimi et al.,
 *   "Skewed-redundant Hall-effect Magnetic Sensor Fusion for
 *   Perturbation-free Indoor Heading Estimation" (IEEE IRC 2020): over a
 *   sliding window of the last λ sample sets it correlates each sensor's axis
 *   with the matching axes of the other sensors and down-weights the axis a
 *   near disturbance has decorrelated.
 *
 * Conventions (everywhere in this API)
 *   - Platform frame FRD: x forward, y right, z down.
 *   - Sensor frame: the chip's own axes. A mounting matrix R_k maps a vector
 *     in sensor k's frame into the platform frame: v_platform = R_k · v_sensor.
 *   - Matrices are 3×3, row-major, `double m[9]` = {m00, m01, m02, m10, ...}.
 *   - Magnetic field in microtesla (µT); angles in degrees unless a name says
 *     `_rad`; time in seconds.
 *   - Heading: clockwise from north in [0, 360). For a level platform the
 *     magnetic heading is atan2(-B_y, B_x); the reported heading adds the
 *     configured declination (east positive), so it is a true heading when a
 *     declination is given and a magnetic one when it is 0.
 *   - Accelerometer: specific force in m/s² in the platform frame, so a level
 *     platform at rest reads about (0, 0, -9.81). When given, the heading is
 *     tilt-compensated with it; when absent the platform is taken as level.
 *
 * Errors
 *   Every function that can fail returns a skewmag_status: SKEWMAG_OK (0) or a
 *   negative code from the table below. A call that fails changes nothing:
 *   no handle, output or caller buffer is modified beyond what its
 *   documentation says. No C++ exception ever leaves the library.
 *
 * Memory
 *   Nothing in this library allocates after a handle exists. The fusion can
 *   live entirely in caller memory (skewmag_fusion_size + skewmag_fusion_init);
 *   skewmag_fusion_create is a convenience that calls malloc once.
 *
 * Threads
 *   A handle is used by one thread at a time; distinct handles are
 *   independent and may be used from different threads at once. Functions
 *   without a handle are thread-safe.
 *
 * Structs that can grow
 *   Structs whose first field is `uint32_t struct_size` are versioned by
 *   size. The caller sets struct_size = sizeof(the struct as its header
 *   declares it). The library MUST NOT read or write beyond the size the caller
 *   declares; fields the caller's (older) header does not have take their
 *   documented defaults. A struct_size smaller than the first released
 *   version of that struct, or larger than the library knows while the
 *   unknown tail is not all zero, is refused with SKEWMAG_ERR_STRUCT_SIZE.
 */
#ifndef SKEWMAG_SKEWMAG_H
#define SKEWMAG_SKEWMAG_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* Export, version                                                          */
/* ------------------------------------------------------------------------ */

#if defined(SKEWMAG_STATIC_DEFINE)
#define SKEWMAG_API
#elif defined(_WIN32)
#if defined(SKEWMAG_BUILDING)
#define SKEWMAG_API __declspec(dllexport)
#else
#define SKEWMAG_API __declspec(dllimport)
#endif
#else
#define SKEWMAG_API __attribute__((visibility("default")))
#endif

/* The version this header describes. The ABI major is SKEWMAG_VERSION_MAJOR;
 * it equals the number in the SONAME (libskewmag.so.1). */
#define SKEWMAG_VERSION_MAJOR 1
#define SKEWMAG_VERSION_MINOR 2
#define SKEWMAG_VERSION_PATCH 2
#define SKEWMAG_VERSION_NUMBER \
  (SKEWMAG_VERSION_MAJOR * 10000 + SKEWMAG_VERSION_MINOR * 100 + SKEWMAG_VERSION_PATCH)
#define SKEWMAG_VERSION_STRING "1.2.2"

/* The version of the library actually loaded, as SKEWMAG_VERSION_NUMBER.
 * A host may check skewmag_version() / 10000 == SKEWMAG_VERSION_MAJOR and
 * skewmag_version() >= SKEWMAG_VERSION_NUMBER. Never fails; no allocation. */
SKEWMAG_API uint32_t skewmag_version(void);
/* The same as a string, e.g. "1.0.0". Static storage. */
SKEWMAG_API const char *skewmag_version_string(void);

/* ------------------------------------------------------------------------ */
/* Errors                                                                   */
/* ------------------------------------------------------------------------ */

/* X(NAME, value, message). Values are pinned: a code never changes its
 * number or meaning, and new codes take new numbers at the end. */
#define SKEWMAG_STATUS_MAP(X)                                                          \
  X(OK, 0, "success")                                                                  \
  X(ERR_NULL, -1, "a required pointer argument is NULL")                               \
  X(ERR_STRUCT_SIZE, -2, "struct_size is not a size this library accepts")             \
  X(ERR_INVALID_ARGUMENT, -3, "an argument is invalid")                                \
  X(ERR_OUT_OF_RANGE, -4, "a setting is outside its documented range")                 \
  X(ERR_NOT_FINITE, -5, "a value is NaN or infinite")                                  \
  X(ERR_NOT_ORTHONORMAL, -6, "a rotation matrix is not orthonormal with determinant +1") \
  X(ERR_SINGULAR, -7, "a matrix is singular or not positive definite")                 \
  X(ERR_BUFFER_TOO_SMALL, -8, "the caller's buffer is too small")                      \
  X(ERR_ALIGNMENT, -9, "the caller's buffer is not aligned as required")               \
  X(ERR_SENSOR_COUNT, -10, "the sensor count does not match the handle's")             \
  X(ERR_UNSUPPORTED, -11, "this combination of settings is not supported")             \
  X(ERR_NO_MEMORY, -12, "memory allocation failed")                                    \
  X(ERR_INTERNAL, -13, "internal error (please report)")                               \
  X(ERR_BUS, -14, "the bus transfer failed")                                           \
  X(ERR_TIMEOUT, -15, "the operation timed out")                                       \
  X(ERR_DEVICE_ID, -16, "the device did not identify as expected")                     \
  X(ERR_SELF_TEST, -17, "the sensor failed its self-test")                             \
  X(ERR_OVERFLOW, -18, "the sensor reported a magnetic overflow")                      \
  X(ERR_NOT_READY, -19, "no data is ready yet")                                        \
  X(ERR_STATE, -20, "the object is not in a state that allows this call")              \
  X(ERR_PARSE, -21, "the input text is malformed")                                     \
  X(ERR_IO, -22, "a file could not be read or written")                                \
  X(ERR_OUT_OF_DOMAIN, -23, "the input is outside the model's domain of validity")     \
  X(ERR_NOT_DETERMINED, -24, "the data do not determine the result")

typedef enum skewmag_status {
#define SKEWMAG_STATUS_ENUM_(name, value, msg) SKEWMAG_##name = value,
  SKEWMAG_STATUS_MAP(SKEWMAG_STATUS_ENUM_)
#undef SKEWMAG_STATUS_ENUM_
  SKEWMAG_STATUS_MAX_ENUM = 0x7FFFFFFF
} skewmag_status;

/* A human-readable sentence for a status; "unknown status" for any other
 * value. Static storage; never NULL. */
SKEWMAG_API const char *skewmag_strerror(skewmag_status status);
/* The status's name without prefix ("ERR_NULL"), or "UNKNOWN". */
SKEWMAG_API const char *skewmag_status_name(skewmag_status status);

/* ------------------------------------------------------------------------ */
/* Mounting: how each sensor sits on the platform                           */
/* ------------------------------------------------------------------------ */

#define SKEWMAG_MAX_SENSORS 8

typedef enum skewmag_mounting_preset {
  /* Table I of the paper, exactly as printed: R_k = Ry(45°)·Rz(γ_k) with
   * γ = 180°, -60°, +60°; three sensors only. Note that all three sensors'
   * z axes map to the same platform direction (sin 45°, 0, cos 45°). */
  SKEWMAG_MOUNTING_PAPER = 0,
  /* A physically consistent tetrahedron-like mounting: R_k = Rz(γ_k)·Ry(45°)
   * with γ_k = 180° + k·360°/n, so the face normals (sensor z axes) are
   * 360°/n apart in azimuth and all tilted 45° from the platform's z axis.
   * Any n from 2 to SKEWMAG_MAX_SENSORS. */
  SKEWMAG_MOUNTING_TETRAHEDRON = 1,
  /* Every sensor aligned with the platform (R_k = identity). */
  SKEWMAG_MOUNTING_ALIGNED = 2,
  SKEWMAG_MOUNTING_MAX_ENUM = 0x7FFFFFFF
} skewmag_mounting_preset;

/* Writes the preset's n rotation matrices into rotations[k][9].
 * Errors: ERR_NULL; ERR_OUT_OF_RANGE for n outside 2..SKEWMAG_MAX_SENSORS or
 * PAPER with n != 3; ERR_INVALID_ARGUMENT for an unknown preset. */
SKEWMAG_API skewmag_status skewmag_mounting_preset_rotations(skewmag_mounting_preset preset,
                                                             uint32_t n,
                                                             double rotations[][9]);

/* R = Rx(roll)·Ry(pitch)·Rz(yaw), angles in degrees; the Eq. 6 convention of
 * the paper written as the product it intends (the printed Eq. 6 has typos).
 * Rx(a) = [1 0 0; 0 c -s; 0 s c], Ry(b) = [c 0 s; 0 1 0; -s 0 c],
 * Rz(g) = [c -s 0; s c 0; 0 0 1]. Errors: ERR_NULL, ERR_NOT_FINITE. */
SKEWMAG_API skewmag_status skewmag_rotation_from_euler(double roll_deg, double pitch_deg,
                                                       double yaw_deg, double rotation[9]);

/* SKEWMAG_OK when `rotation` is orthonormal with determinant +1 within 1e-6
 * (max-abs error of RᵀR - I); ERR_NOT_ORTHONORMAL otherwise. */
SKEWMAG_API skewmag_status skewmag_rotation_check(const double rotation[9]);

/* ------------------------------------------------------------------------ */
/* Fusion configuration                                                     */
/* ------------------------------------------------------------------------ */

typedef enum skewmag_method {
  /* One sensor's heading, no fusion: the paper's naive estimate. */
  SKEWMAG_METHOD_RAW = 0,
  /* A linear Kalman filter over all 3n rotated, normalised axes; the field
   * direction is a random walk. The paper's "Kalman filter" baseline. */
  SKEWMAG_METHOD_KALMAN = 1,
  /* The paper's correlation-weighted fusion (Eq. 5, 7, 11-15). */
  SKEWMAG_METHOD_CORRELATION = 2,
  /* Since 1.1. Gradient compensation beyond the paper: the field at each
   * sensor's position is modelled as the Earth's (uniform, of the reference
   * intensity and inclination) plus a near point dipole, and heading and
   * dipole are estimated together over time (docs/compensation.md). Needs
   * sensor positions (position_m) that are not all equal. Falls back to the
   * correlation fusion while the dipole is not observable and says so
   * (skewmag_output.heading_source). */
  SKEWMAG_METHOD_DIPOLE = 3,
  SKEWMAG_METHOD_MAX_ENUM = 0x7FFFFFFF
} skewmag_method;

typedef enum skewmag_scalar {
  SKEWMAG_SCALAR_DOUBLE = 0, /* the engine computes in double */
  SKEWMAG_SCALAR_FLOAT = 1,  /* the engine computes in float (as on an MCU) */
  SKEWMAG_SCALAR_MAX_ENUM = 0x7FFFFFFF
} skewmag_scalar;

/* Eq. 14's numerator. The paper prints r_ηa² + r_ηb² + 2·r_ηa·r_ηb·r_ab; the
 * multiple-correlation coefficient of η on (a, b) has -2·r_ηa·r_ηb·r_ab, and
 * only that form is bounded by 1. TEXTBOOK is the default. PRINTED is only
 * defined for three sensors. */
typedef enum skewmag_joint_form {
  SKEWMAG_JOINT_TEXTBOOK = 0,
  SKEWMAG_JOINT_PRINTED = 1,
  SKEWMAG_JOINT_MAX_ENUM = 0x7FFFFFFF
} skewmag_joint_form;

/* The paper's two window lengths (100 ms and 500 ms at 100 Hz). */
#define SKEWMAG_WINDOW_PAPER_SHORT 10u
#define SKEWMAG_WINDOW_PAPER_LONG 50u
#define SKEWMAG_WINDOW_MIN 2u
#define SKEWMAG_WINDOW_MAX 256u

typedef struct skewmag_fusion_config {
  uint32_t struct_size;        /* sizeof(skewmag_fusion_config) */
  skewmag_method method;       /* default CORRELATION */
  skewmag_scalar scalar;       /* default DOUBLE */
  uint32_t sensor_count;       /* n, 2..SKEWMAG_MAX_SENSORS; default 3 */
  uint32_t window;             /* λ, SKEWMAG_WINDOW_MIN..MAX; default 50 */
  skewmag_joint_form joint_form; /* default TEXTBOOK */
  double epsilon;              /* Eq. 14's ε, [0, 1]; default 1e-6 */
  /* A window series whose standard deviation (in normalised units, the field
   * divided by its norm) is below min_std is "flat": its correlations are
   * undefined and taken as 0; an axis on which every sensor is flat gets
   * equal weights. (0, 1); default 1e-4. */
  double min_std;
  double declination_deg;      /* added to the magnetic heading, [-180, 180]; default 0 */
  uint32_t raw_sensor;         /* which sensor METHOD_RAW uses, < n; default 0 */
  uint32_t reserved0;          /* must be 0 */
  /* METHOD_KALMAN: per-update variance of the random walk of the normalised
   * field, and the variance of one normalised sensor axis. Both > 0;
   * defaults 1e-3 and 1e-2. */
  double kalman_process_noise;
  double kalman_measurement_noise;
  /* Sensor k's mounting, sensor → platform, row-major; must be orthonormal
   * with determinant +1. Default: SKEWMAG_MOUNTING_PAPER for n = 3,
   * SKEWMAG_MOUNTING_TETRAHEDRON otherwise. Rows k >= n are ignored. */
  double mounting[SKEWMAG_MAX_SENSORS][9];

  /* ---- since 1.1: where the sensors are, and what the Earth's field is ---- */
  /* Sensor k's position on the platform, metres, platform frame, from a
   * fixed point of the platform (its centre is the natural choice: outputs
   * that name a position are relative to the same point). Finite, each
   * |component| <= 10 m. Default all zero, meaning "unknown": the gradient
   * evidence is then off and METHOD_DIPOLE is refused. */
  double position_m[SKEWMAG_MAX_SENSORS][3];
  /* The undisturbed field here: total intensity in µT and inclination in
   * degrees (positive when the field points below the horizon, as in the
   * northern hemisphere), e.g. from skewmag_geomag_evaluate (total_nt / 1000
   * and inclination_deg). reference_field_ut = 0 (the default) means
   * unknown: the norm and dip evidence are then off. Otherwise
   * reference_field_ut in [1, 200] and reference_inclination_deg in [-90, 90]. */
  double reference_field_ut;
  double reference_inclination_deg;
  /* Disturbance detection: 1 (default) computes the evidence, the score and
   * the SKEWMAG_OUT_DISTURBED flag on every update; 0 leaves them 0. */
  uint32_t detection;
  uint32_t reserved1;          /* must be 0 */
  /* The flag is set when disturbance_score exceeds this; > 0, default 1. */
  double detect_threshold;
  /* ---- since 1.1: the detector's tolerances (docs/detection.md says how
   * the defaults were calibrated). Each evidence is its deviation divided by
   * its tolerance, so 1 = at tolerance. All finite and > 0. */
  /* |mean calibrated field| − reference_field_ut, µT. Default 1.2 (1 before
   * 1.2.1). */
  double norm_tolerance_ut;
  /* Dip of the mean field − reference_inclination_deg, degrees; with a gyro
   * in the sample set (and detect_gyro, gyro_aiding 1), the smaller of the
   * dips against the accelerometer's vertical and against the
   * gyro-propagated one (which ignores the accelerometer while the platform
   * turns faster than 10°/s and, since 1.2.2, while the accelerometer moves
   * more than 2° away from it, as speeding up or braking does, for at most
   * 5 s). Default 1.75 (2 before 1.2.1). */
  double dip_tolerance_deg;
  /* RMS over the sensors of their (smoothed) difference from the sensors'
   * mean field vector, µT: the residual of a uniform-field fit. Default 0.7. */
  double gradient_tolerance_ut;
  /* 1 − the lowest joint correlation ρ (Eq. 14) on an axis that moved in the
   * window, dimensionless, <= 1. Default 0.9. */
  double correlation_tolerance;
  /* Norm, dip and gradient deviations are smoothed by an exponential moving
   * average over this many samples (1 = none; latency about this many
   * samples). 1..1000, default 5. */
  uint32_t detect_smoothing;
  uint32_t reserved2;          /* must be 0 */
  /* ---- since 1.1: gyroscope aiding (docs/gyro.md), used on the sample sets
   * that carry a rate (has_gyro). An error-state Kalman filter over the
   * heading and the bias of the rate about the vertical: the gyro propagates
   * the heading on every such set and the magnetometer heading corrects it
   * only where the detector allows (SKEWMAG_OUT_DISTURBED clear or, since
   * 1.2.2, a disturbance_score up to 2, twice the flag's default threshold),
   * or METHOD_DIPOLE's compensated heading while it is observable).
   * heading_sigma_deg then comes from its covariance. */
  /* 1 (default): aid with the gyro when a sample set has one; 0: ignore it. */
  uint32_t gyro_aiding;
  uint32_t reserved3;          /* must be 0 */
  /* Rate noise density (angle random walk), °/s/√Hz; (0, 10]. Default 0.01
   * (MPU-9250 class). */
  double gyro_noise_dps_rthz;
  /* Bias instability, modelled as a rate random walk, °/s/√s; (0, 10].
   * Default 0.002. */
  double gyro_bias_walk_dps_rts;
  /* 1σ of the bias about the vertical when aiding (re)starts, °/s; (0, 50].
   * Default 1 (a gyro calibrated at rest; a few °/s for an uncalibrated one). */
  double gyro_bias_sigma_dps;
  /* 1σ of one update's magnetometer heading as a correction of the gyro's,
   * degrees, as if independent from update to update; (0, 90]. The heading
   * errors of a magnetometer are not white (slow biases, heading-dependent
   * residuals), so this is their σ scaled up by √(2·correlation time ·
   * update rate). Larger: a slower, smoother correction. Default 10 (about
   * 1° correlated over 0.5 s at 100 Hz; docs/gyro.md). */
  double gyro_mag_sigma_deg;
  /* ---- since 1.2: the gyro evidence of the detector (docs/detection.md),
   * on the sample sets that carry a rate (has_gyro) while gyro_aiding is 1
   * (gyro_aiding 0 ignores the gyro altogether). The gyro integrates the heading; a line (offset and gyro bias),
   * fitted over about 60 s to the magnetometer heading's difference from it
   * on the sets the other evidence calls clean, predicts that difference; a
   * disturbance across the magnetic meridian, which changes neither norm nor
   * dip, shows as the magnetometer heading's departure from the prediction.
   * Reported in skewmag_output.evidence_gyro. */
  /* 1 (default): compute the gyro evidence and count it in the score; 0: off. */
  uint32_t detect_gyro;
  uint32_t reserved4;          /* must be 0 */
  /* The departure (smoothed over detect_smoothing samples), degrees, that
   * counts as 1; (0, 180]. Default 6 (about 2.2 µT across the meridian
   * where the horizontal field is 21 µT; 5 before 1.2.1). It adds in
   * quadrature with the norm and dip evidence: the three are the components
   * of one field departure. */
  double gyro_heading_tolerance_deg;
} skewmag_fusion_config;

/* Fills the first `size` bytes of *config with the defaults above for n = 3
 * and sets struct_size = size; bytes past the struct this library knows are
 * zeroed. Writes nothing beyond `size`. Since 1.1; the macro below makes
 * skewmag_fusion_config_default(&c) call it with sizeof c.
 * Errors: ERR_NULL; ERR_STRUCT_SIZE for a size below the 1.0 struct's. */
SKEWMAG_API skewmag_status skewmag_fusion_config_default_sized(skewmag_fusion_config *config,
                                                                size_t size);
/* The 1.0 entry point, kept for hosts built against 1.0 (whose struct is
 * smaller and who do not set struct_size first): fills only the 1.0 part of
 * the struct and sets struct_size to its size, so the fields added since
 * take their defaults inside the library. Errors: ERR_NULL. */
SKEWMAG_API skewmag_status skewmag_fusion_config_default(skewmag_fusion_config *config);
#define skewmag_fusion_config_default(config) \
  skewmag_fusion_config_default_sized((config), sizeof *(config))

/* Validates a configuration without creating anything. Errors: ERR_NULL,
 * ERR_STRUCT_SIZE, ERR_OUT_OF_RANGE, ERR_NOT_FINITE, ERR_NOT_ORTHONORMAL,
 * ERR_INVALID_ARGUMENT (unknown enum value, reserved field not 0),
 * ERR_UNSUPPORTED (JOINT_PRINTED with n != 3). */
SKEWMAG_API skewmag_status skewmag_fusion_config_check(const skewmag_fusion_config *config);

/* ------------------------------------------------------------------------ */
/* Per-sensor calibration (applied before fusion)                           */
/* ------------------------------------------------------------------------ */

/* The calibrated field of sensor k in its own frame is
 *     c = misalignment · soft_iron · (m - hard_iron_ut),
 * where m is the measured field (µT, sensor frame). soft_iron carries the
 * scale factors and the non-orthogonality (Eq. 7's S and the soft iron);
 * misalignment is a small rotation correcting the mounting (Eq. 7's M), so
 * the platform-frame field is mounting_k · c. */
typedef struct skewmag_calibration {
  uint32_t struct_size;     /* sizeof(skewmag_calibration) */
  uint32_t reserved0;       /* must be 0 */
  double hard_iron_ut[3];   /* default 0 */
  double soft_iron[9];      /* invertible; default identity */
  double misalignment[9];   /* orthonormal, det +1; default identity */
} skewmag_calibration;

/* Identity calibration with struct_size set. Errors: ERR_NULL. */
SKEWMAG_API skewmag_status skewmag_calibration_default(skewmag_calibration *calibration);

/* ------------------------------------------------------------------------ */
/* Samples and outputs                                                      */
/* ------------------------------------------------------------------------ */

/* Per-sensor flags in a sample set. 0 means a good sample. A sensor whose
 * sample is flagged, or whose field is not finite, is zero, or has a norm
 * above SKEWMAG_FIELD_LIMIT_UT, is invalid for that set: it gets weight 0
 * and the fusion continues on the others. */
#define SKEWMAG_SAMPLE_MISSING 0x1u  /* no reading this time */
#define SKEWMAG_SAMPLE_OVERFLOW 0x2u /* the chip's overflow flag (AK8963 HOFL) */
#define SKEWMAG_SAMPLE_STALE 0x4u    /* a repeated, not a new, reading */
#define SKEWMAG_FIELD_LIMIT_UT 10000.0

typedef struct skewmag_sample_set {
  uint32_t struct_size;   /* sizeof(skewmag_sample_set) */
  uint32_t sensor_count;  /* must equal the handle's n */
  double t;               /* acquisition time, s; finite; copied to the output */
  /* Measured field of sensor k in its own frame, µT (after the chip's
   * sensitivity adjustment, before hard/soft-iron calibration). */
  double field_ut[SKEWMAG_MAX_SENSORS][3];
  uint32_t flags[SKEWMAG_MAX_SENSORS]; /* SKEWMAG_SAMPLE_* per sensor */
  uint32_t has_accel;     /* 1: accel is given and used for tilt; 0: level */
  uint32_t reserved0;     /* must be 0 */
  double accel[3];        /* specific force, m/s², platform frame; finite, non-zero */

  /* ---- since 1.1 ---- */
  uint32_t has_gyro;      /* 1: gyro_rad_s is given (see gyroscope aiding); 0: none */
  uint32_t reserved1;     /* must be 0 */
  double gyro_rad_s[3];   /* angular rate, rad/s, platform frame FRD; finite */
} skewmag_sample_set;

/* Status bits of an output. */
#define SKEWMAG_OUT_HEADING_VALID 0x1u  /* heading computed from this set */
#define SKEWMAG_OUT_HEADING_HELD 0x2u   /* no heading could be computed now; the
                                           last valid one is repeated (or 0) */
#define SKEWMAG_OUT_NO_VALID_SENSOR 0x4u /* every sensor was invalid */
#define SKEWMAG_OUT_SENSOR_DROPPED 0x8u /* at least one sensor was invalid */
#define SKEWMAG_OUT_WINDOW_FILLING 0x10u /* fewer than two sensors have λ valid
                                           samples in the window: equal weights */
#define SKEWMAG_OUT_AXIS_QUIET_X 0x20u  /* every sensor's x series was flat: */
#define SKEWMAG_OUT_AXIS_QUIET_Y 0x40u  /*   that axis got equal weights    */
#define SKEWMAG_OUT_AXIS_QUIET_Z 0x80u
#define SKEWMAG_OUT_TILT_COMPENSATED 0x100u /* accel was used */
/* Since 1.1. */
#define SKEWMAG_OUT_DISTURBED 0x200u     /* disturbance_score > detect_threshold */
#define SKEWMAG_OUT_SOURCE_TRACKED 0x400u /* source_position_m / source_moment_am2 hold
                                            a near source's current estimate */
#define SKEWMAG_OUT_GYRO_AIDED 0x800u    /* the gyro propagated the heading */
#define SKEWMAG_OUT_UNOBSERVABLE 0x1000u /* METHOD_DIPOLE could not separate the
                                            source from the Earth's field now */

/* Where the reported heading came from (skewmag_output.heading_source). */
typedef enum skewmag_heading_source {
  SKEWMAG_HEADING_FUSION = 0,   /* the configured method's fused field */
  SKEWMAG_HEADING_DIPOLE = 1,   /* METHOD_DIPOLE's joint heading-and-source estimate */
  SKEWMAG_HEADING_GYRO = 2,     /* propagated by the gyro through a disturbance */
  SKEWMAG_HEADING_HELD = 3,     /* nothing trustworthy: the last good heading, its
                                   uncertainty growing */
  SKEWMAG_HEADING_SOURCE_MAX_ENUM = 0x7FFFFFFF
} skewmag_heading_source;

/* Indices of skewmag_output.evidence. */
#define SKEWMAG_EVIDENCE_NORM 0        /* sensors' field norms vs reference_field_ut */
#define SKEWMAG_EVIDENCE_DIP 1         /* dip angle vs reference_inclination_deg */
#define SKEWMAG_EVIDENCE_GRADIENT 2    /* disagreement between sensors at different positions */
#define SKEWMAG_EVIDENCE_CORRELATION 3 /* the paper's joint correlations */
#define SKEWMAG_EVIDENCE_COUNT 4
/* Since 1.2: bit of evidence_mask set when evidence_gyro was computed (the
 * gyro evidence has its own field: evidence[] cannot grow). */
#define SKEWMAG_EVIDENCE_MASK_GYRO 0x10u

typedef struct skewmag_output {
  uint32_t struct_size;   /* sizeof(skewmag_output), set by the caller */
  uint32_t status;        /* SKEWMAG_OUT_* bits */
  double t;               /* the sample set's t */
  double heading_deg;     /* magnetic heading + declination, [0, 360) */
  double magnetic_heading_deg; /* [0, 360) */
  /* The fused field in the platform frame, µT: the method's fused direction
   * scaled to the mean calibrated norm of the sensors it used. */
  double field_ut[3];
  /* The fused direction the heading is computed from (Eq. 7 for the
   * correlation method; unit length up to the weighting). */
  double direction[3];
  /* J_k's diagonal (Eq. 11), per sensor k and platform axis x, y, z; for
   * each axis the weights of the valid sensors sum to 1, invalid ones are 0.
   * RAW puts 1 on its sensor, KALMAN reports its per-sensor gains' share. */
  double weights[SKEWMAG_MAX_SENSORS][3];
  /* ρ_k (Eq. 12/14), per sensor and axis; 0 where undefined. */
  double joint_correlation[SKEWMAG_MAX_SENSORS][3];
  uint32_t valid_mask;    /* bit k set: sensor k was valid in this set */
  uint32_t used_mask;     /* bit k set: sensor k contributed to the heading */

  /* ---- since 1.1 ---- */
  /* 1σ uncertainty of heading_deg, degrees (finite; grows while held). */
  double heading_sigma_deg;
  /* How strongly the evidence says the field is not the Earth's alone:
   * 0 = consistent with the Earth's field; SKEWMAG_OUT_DISTURBED is set above
   * the configured detect_threshold (docs/detection.md): the largest of
   * √(norm² + dip² + gyro²), gradient and correlation (before 1.2.1 the gyro
   * evidence counted on its own). 0 when detection is off. */
  double disturbance_score;
  /* Each evidence on its own, scaled so that 1 is its tolerance; 0 where
   * evidence_mask says it was not available (no reference, no positions...). */
  double evidence[SKEWMAG_EVIDENCE_COUNT];
  uint32_t evidence_mask;  /* bit i set: evidence[i] was computed */
  skewmag_heading_source heading_source;
  /* The tracked near source (valid with SKEWMAG_OUT_SOURCE_TRACKED, else 0):
   * its position relative to the platform's reference point and its dipole
   * moment, both in the platform frame, in m and A·m². */
  double source_position_m[3];
  double source_moment_am2[3];

  /* ---- since 1.2 ---- */
  /* The gyro evidence (skewmag_fusion_config.detect_gyro), scaled so that 1
   * is gyro_heading_tolerance_deg; 0 unless evidence_mask has
   * SKEWMAG_EVIDENCE_MASK_GYRO (no gyro in the set, no clean reference yet,
   * steeply tilted...). Counted in disturbance_score with norm and dip. */
  double evidence_gyro;
} skewmag_output;

/* ------------------------------------------------------------------------ */
/* The fusion handle                                                        */
/* ------------------------------------------------------------------------ */

typedef struct skewmag_fusion_s skewmag_fusion;

/* Bytes and alignment a fusion with this configuration needs in caller
 * memory. The size grows with n·λ (the window) plus a constant; it depends
 * on scalar and method. Errors: as skewmag_fusion_config_check. */
SKEWMAG_API skewmag_status skewmag_fusion_size(const skewmag_fusion_config *config,
                                               size_t *size, size_t *alignment);

/* Builds a fusion inside `memory` (`size` bytes, aligned to at least the
 * alignment skewmag_fusion_size reported) and stores its handle in *fusion.
 * Never allocates; the memory must outlive the handle, which needs no
 * destruction (just stop using it). Errors: as skewmag_fusion_config_check,
 * plus ERR_BUFFER_TOO_SMALL, ERR_ALIGNMENT. */
SKEWMAG_API skewmag_status skewmag_fusion_init(const skewmag_fusion_config *config,
                                               void *memory, size_t size,
                                               skewmag_fusion **fusion);

/* As skewmag_fusion_size + malloc + skewmag_fusion_init. Release with
 * skewmag_fusion_destroy. Errors: as init, plus ERR_NO_MEMORY. */
SKEWMAG_API skewmag_status skewmag_fusion_create(const skewmag_fusion_config *config,
                                                 skewmag_fusion **fusion);
/* Frees a handle made by skewmag_fusion_create. NULL, and a handle made by
 * skewmag_fusion_init (whose memory the caller owns), are ignored. */
SKEWMAG_API void skewmag_fusion_destroy(skewmag_fusion *fusion);

/* Empties the window and the filter state; configuration and calibration
 * stay. Errors: ERR_NULL. No allocation. */
SKEWMAG_API skewmag_status skewmag_fusion_reset(skewmag_fusion *fusion);

/* Sets sensor k's calibration (k < n). Takes effect from the next update;
 * the window keeps its samples. Errors: ERR_NULL, ERR_STRUCT_SIZE,
 * ERR_OUT_OF_RANGE (k), ERR_NOT_FINITE, ERR_SINGULAR (soft_iron),
 * ERR_NOT_ORTHONORMAL (misalignment), ERR_INVALID_ARGUMENT (reserved0). */
SKEWMAG_API skewmag_status skewmag_fusion_set_calibration(skewmag_fusion *fusion, uint32_t sensor,
                                                          const skewmag_calibration *calibration);

/* Copies the configuration the handle runs with (up to config->struct_size
 * bytes, which the caller sets). Errors: ERR_NULL, ERR_STRUCT_SIZE. */
SKEWMAG_API skewmag_status skewmag_fusion_get_config(const skewmag_fusion *fusion,
                                                     skewmag_fusion_config *config);

/* Fuses one sample set. `output` may be NULL (the result is kept and can be
 * read with skewmag_fusion_last_output); when given, the caller sets
 * output->struct_size. O(1) work whatever λ is; no allocation.
 * Errors: ERR_NULL, ERR_STRUCT_SIZE, ERR_SENSOR_COUNT, ERR_NOT_FINITE (t or
 * accel), ERR_INVALID_ARGUMENT (zero accel, reserved0, unknown flag bits).
 * Invalid sensor readings are not errors (see SKEWMAG_SAMPLE_*). */
SKEWMAG_API skewmag_status skewmag_fusion_update(skewmag_fusion *fusion,
                                                 const skewmag_sample_set *sample,
                                                 skewmag_output *output);

/* Fuses `count` sample sets in order, as `count` calls of
 * skewmag_fusion_update would. samples[0].struct_size is the stride of the
 * samples array (every element must carry the same struct_size); likewise
 * outputs[0].struct_size for outputs, which may be NULL. All inputs are
 * validated before the first is fused: on an error nothing is fused and
 * *index_of_error (may be NULL) names the offending element.
 * Errors: as skewmag_fusion_update. */
SKEWMAG_API skewmag_status skewmag_fusion_update_batch(skewmag_fusion *fusion,
                                                       const skewmag_sample_set *samples,
                                                       size_t count, skewmag_output *outputs,
                                                       size_t *index_of_error);

/* The output of the latest update (all zero with status 0 before the first).
 * The caller sets output->struct_size. Errors: ERR_NULL, ERR_STRUCT_SIZE. */
SKEWMAG_API skewmag_status skewmag_fusion_last_output(const skewmag_fusion *fusion,
                                                      skewmag_output *output);

#ifdef __cplusplus
} /* extern "C" */
#endif

/* ------------------------------------------------------------------------ */
/* Capabilities beyond the fusion, in data-flow order (each header can also  */
/* be included on its own).                                                  */
/* ------------------------------------------------------------------------ */
/* capability headers */
#include "skewmag/driver.h"
#include "skewmag/log.h"
#include "skewmag/calibration.h"
#include "skewmag/geomag.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* One entry point for hosts that dlopen the library                        */
/* ------------------------------------------------------------------------ */

/* The function table. Append-only: version N+1 is version N with members
 * added at the end, so a host that asked for version N reads a prefix it
 * knows. struct_size is the size of the table the library returns. Every
 * function of every header is here except skewmag_get_api itself. A host that
 * defines SKEWMAG_NO_PROTOTYPES does not see skewmag_get_api's prototype and
 * resolves it with dlsym as a PFN_skewmag_get_api (test/dlopen_host_test.c). */
#define SKEWMAG_API_VERSION 1u

typedef struct skewmag_api {
  uint32_t struct_size;
  uint32_t api_version;
  /* version 1: skewmag.h */
  uint32_t (*version)(void);
  const char *(*version_string)(void);
  const char *(*strerror)(skewmag_status);
  const char *(*status_name)(skewmag_status);
  skewmag_status (*mounting_preset_rotations)(skewmag_mounting_preset, uint32_t, double[][9]);
  skewmag_status (*rotation_from_euler)(double, double, double, double[9]);
  skewmag_status (*rotation_check)(const double[9]);
  skewmag_status (*fusion_config_default)(skewmag_fusion_config *);
  skewmag_status (*fusion_config_check)(const skewmag_fusion_config *);
  skewmag_status (*calibration_default)(skewmag_calibration *);
  skewmag_status (*fusion_size)(const skewmag_fusion_config *, size_t *, size_t *);
  skewmag_status (*fusion_init)(const skewmag_fusion_config *, void *, size_t, skewmag_fusion **);
  skewmag_status (*fusion_create)(const skewmag_fusion_config *, skewmag_fusion **);
  void (*fusion_destroy)(skewmag_fusion *);
  skewmag_status (*fusion_reset)(skewmag_fusion *);
  skewmag_status (*fusion_set_calibration)(skewmag_fusion *, uint32_t, const skewmag_calibration *);
  skewmag_status (*fusion_get_config)(const skewmag_fusion *, skewmag_fusion_config *);
  skewmag_status (*fusion_update)(skewmag_fusion *, const skewmag_sample_set *, skewmag_output *);
  skewmag_status (*fusion_update_batch)(skewmag_fusion *, const skewmag_sample_set *, size_t,
                                        skewmag_output *, size_t *);
  skewmag_status (*fusion_last_output)(const skewmag_fusion *, skewmag_output *);
  /* version 1: driver.h */
  skewmag_status (*linux_i2c_open)(const char *path, skewmag_linux_i2c **out);
  void (*linux_i2c_close)(skewmag_linux_i2c *bus);
  skewmag_status (*linux_i2c_transport)(skewmag_linux_i2c *bus, skewmag_transport *out);
  skewmag_status (*mpu9250_enable_bypass)(const skewmag_transport *transport, uint8_t mpu_addr, uint8_t *who_am_i);
  skewmag_status (*ak8963_config_default)(skewmag_ak8963_config *config);
  skewmag_status (*ak8963_probe)(const skewmag_transport *transport, uint8_t addr, uint8_t *wia);
  skewmag_status (*ak8963_size)(size_t *size, size_t *alignment);
  skewmag_status (*ak8963_init)(const skewmag_ak8963_config *config, const skewmag_transport *transport, uint8_t addr, void *memory, size_t size, skewmag_ak8963 **out);
  skewmag_status (*ak8963_create)(const skewmag_ak8963_config *config, const skewmag_transport *transport, uint8_t addr, skewmag_ak8963 **out);
  void (*ak8963_destroy)(skewmag_ak8963 *dev);
  skewmag_status (*ak8963_start)(skewmag_ak8963 *dev);
  skewmag_status (*ak8963_set_mode)(skewmag_ak8963 *dev, skewmag_ak8963_mode mode);
  skewmag_status (*ak8963_trigger)(skewmag_ak8963 *dev);
  skewmag_status (*ak8963_read)(skewmag_ak8963 *dev, uint32_t timeout_us, skewmag_ak8963_sample *sample);
  skewmag_status (*ak8963_self_test_run)(skewmag_ak8963 *dev, skewmag_ak8963_self_test *result);
  skewmag_status (*ak8963_get_stats)(const skewmag_ak8963 *dev, skewmag_ak8963_stats *stats);
  skewmag_status (*ak8963_parse_burst)(const uint8_t burst[8], uint32_t output_bits, const uint8_t asa[3], skewmag_ak8963_sample *sample);
  skewmag_status (*acquisition_config_default)(skewmag_acquisition_config *config);
  skewmag_status (*acquisition_size)(size_t *size, size_t *alignment);
  skewmag_status (*acquisition_init)(const skewmag_acquisition_config *config, skewmag_ak8963 *const *sensors, void *memory, size_t size, skewmag_acquisition **out);
  skewmag_status (*acquisition_create)(const skewmag_acquisition_config *config, skewmag_ak8963 *const *sensors, skewmag_acquisition **out);
  void (*acquisition_destroy)(skewmag_acquisition *acq);
  skewmag_status (*acquisition_start)(skewmag_acquisition *acq);
  skewmag_status (*acquisition_step)(skewmag_acquisition *acq, skewmag_sample_set *set, skewmag_fusion *fusion, skewmag_output *output);
  skewmag_status (*simbus_create)(skewmag_simbus **out);
  void (*simbus_destroy)(skewmag_simbus *bus);
  skewmag_status (*simchip_config_default)(skewmag_simchip_config *config);
  skewmag_status (*simbus_add_chip)(skewmag_simbus *bus, uint8_t addr, skewmag_field_fn field_fn, void *ctx, const skewmag_simchip_config *config);
  skewmag_status (*simbus_add_mpu9250)(skewmag_simbus *bus, uint8_t mpu_addr);
  skewmag_status (*simbus_transport)(skewmag_simbus *bus, skewmag_transport *out);
  skewmag_status (*simbus_set_realtime)(skewmag_simbus *bus, uint32_t realtime);
  skewmag_status (*simbus_now_us)(const skewmag_simbus *bus, uint64_t *now_us);
  skewmag_status (*simbus_inject_fault)(skewmag_simbus *bus, uint8_t addr, skewmag_sim_fault fault, uint32_t count, uint32_t value);
  skewmag_status (*simbus_chip_stats)(const skewmag_simbus *bus, uint8_t addr, skewmag_simchip_stats *stats);
  /* version 1: log.h */
  skewmag_status (*log_open)(const char *path, skewmag_log **log, skewmag_log_error *error);
  void (*log_close)(skewmag_log *log);
  skewmag_status (*log_info)(const skewmag_log *log, uint32_t *sensor_count, uint32_t *columns);
  skewmag_status (*log_read)(skewmag_log *log, skewmag_sample_set *sample, skewmag_log_extras *extras, skewmag_log_error *error);
  /* version 1: calibration.h */
  skewmag_status (*calibration_fit_config_default)(skewmag_calibration_fit_config *config);
  skewmag_status (*calibration_fit_config_check)(const skewmag_calibration_fit_config *config);
  skewmag_status (*calibration_fit_size)(const skewmag_calibration_fit_config *config, size_t *size, size_t *alignment);
  skewmag_status (*calibration_fit_init)(const skewmag_calibration_fit_config *config, void *memory, size_t size, skewmag_calibration_fit **fit);
  skewmag_status (*calibration_fit_create)(const skewmag_calibration_fit_config *config, skewmag_calibration_fit **fit);
  void (*calibration_fit_destroy)(skewmag_calibration_fit *fit);
  skewmag_status (*calibration_fit_reset)(skewmag_calibration_fit *fit);
  skewmag_status (*calibration_reference_field)(double magnetic_heading_deg, const double specific_force[3], double field_ut, double inclination_deg, double out_ut[3]);
  skewmag_status (*calibration_fit_add)(skewmag_calibration_fit *fit, uint32_t sensor, const double field_ut[3]);
  skewmag_status (*calibration_fit_add_set)(skewmag_calibration_fit *fit, const skewmag_sample_set *sample, const double reference_ut[3]);
  skewmag_status (*calibration_fit_solve)(skewmag_calibration_fit *fit);
  skewmag_status (*calibration_fit_get_result)(const skewmag_calibration_fit *fit, uint32_t sensor, skewmag_calibration_fit_result *result);
  const char * (*calibration_fit_message)(const skewmag_calibration_fit *fit);
  skewmag_status (*calibration_fit_apply)(const skewmag_calibration_fit *fit, skewmag_fusion *fusion);
  skewmag_status (*calibration_fit_save)(const skewmag_calibration_fit *fit, const char *path, char *message, size_t message_size);
  skewmag_status (*calibration_file_parse)(const char *text, size_t length, skewmag_calibration *calibrations, uint32_t capacity, uint32_t *sensor_count, char *message, size_t message_size);
  skewmag_status (*calibration_file_load)(const char *path, skewmag_calibration *calibrations, uint32_t capacity, uint32_t *sensor_count, char *message, size_t message_size);
  skewmag_status (*calibration_file_save)(const char *path, const skewmag_calibration *calibrations, uint32_t count, char *message, size_t message_size);
  skewmag_status (*fusion_load_calibration_file)(skewmag_fusion *fusion, const char *path, char *message, size_t message_size);
  /* version 1: geomag.h */
  skewmag_status (*geomag_model_size)(size_t *size, size_t *alignment);
  skewmag_status (*geomag_model_init_text)(const char *text, size_t length, void *memory, size_t size, skewmag_geomag_model **model, skewmag_geomag_error *error);
  skewmag_status (*geomag_model_init_file)(const char *path, void *memory, size_t size, skewmag_geomag_model **model, skewmag_geomag_error *error);
  skewmag_status (*geomag_model_init_default)(void *memory, size_t size, skewmag_geomag_model **model, skewmag_geomag_error *error);
  skewmag_status (*geomag_model_create)(const char *path, skewmag_geomag_model **model, skewmag_geomag_error *error);
  void (*geomag_model_destroy)(skewmag_geomag_model *model);
  skewmag_status (*geomag_model_get_info)(const skewmag_geomag_model *model, skewmag_geomag_model_info *info);
  skewmag_status (*geomag_evaluate)(const skewmag_geomag_model *model, double latitude_deg, double longitude_deg, double height_km, double decimal_year, skewmag_geomag_field *out);
  skewmag_status (*geomag_decimal_year)(int32_t year, int32_t month, int32_t day, double *decimal_year);
  skewmag_status (*geomag_apply_declination)(const skewmag_geomag_field *field, skewmag_fusion_config *config);
  /* since 1.1 (present when struct_size covers them) */
  skewmag_status (*fusion_config_default_sized)(skewmag_fusion_config *config, size_t size);
  /* since 1.2 */
  skewmag_status (*geomag_apply_field)(const skewmag_geomag_field *field, skewmag_fusion_config *config);
} skewmag_api;

/* The table for `version` (1 ..= SKEWMAG_API_VERSION of the loaded library),
 * or NULL for a version this library does not provide. Static storage. */
typedef const skewmag_api *(*PFN_skewmag_get_api)(uint32_t version);
#ifndef SKEWMAG_NO_PROTOTYPES
SKEWMAG_API const skewmag_api *skewmag_get_api(uint32_t version);
#endif

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* SKEWMAG_SKEWMAG_H */
