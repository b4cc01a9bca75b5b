#include "sim/bench.hpp"

#include <cmath>

#include "sim/ahrs_baseline.hpp"

namespace skewmag::sim {

const std::vector<BenchMethod>& bench_methods() {
  static const std::vector<BenchMethod> m = {
      {"Raw Estimation", SKEWMAG_METHOD_RAW, SKEWMAG_WINDOW_PAPER_LONG, 16.79, 63.41},
      {"Kalman Filter", SKEWMAG_METHOD_KALMAN, SKEWMAG_WINDOW_PAPER_LONG, 12.28, 36.65},
      {"Proposed [lambda=10]", SKEWMAG_METHOD_CORRELATION, SKEWMAG_WINDOW_PAPER_SHORT, 11.92, 18.60},
      {"Proposed [lambda=50]", SKEWMAG_METHOD_CORRELATION, SKEWMAG_WINDOW_PAPER_LONG, 10.37, 12.74},
      // Beyond the paper (issue 10): not in Table II, so no paper figures.
      {"Dipole tracker", SKEWMAG_METHOD_DIPOLE, SKEWMAG_WINDOW_PAPER_LONG, NAN, NAN},
      // With the gyro (issue 10): the single-magnetometer AHRS with magnetic
      // rejection as the baseline, then ours.
      {"AHRS+rejection (1 mag)", SKEWMAG_METHOD_RAW, SKEWMAG_WINDOW_PAPER_LONG, NAN, NAN, true, true},
      {"Correlation+gyro", SKEWMAG_METHOD_CORRELATION, SKEWMAG_WINDOW_PAPER_LONG, NAN, NAN, true},
      {"Dipole+gyro", SKEWMAG_METHOD_DIPOLE, SKEWMAG_WINDOW_PAPER_LONG, NAN, NAN, true},
  };
  return m;
}

skewmag_status run_accuracy_bench(const BenchOptions& o, BenchResult* out, io::ParseError* err,
                                  const std::function<void(double)>& progress) {
  if (!out) return SKEWMAG_ERR_NULL;
  if (o.runs < 1) return SKEWMAG_ERR_OUT_OF_RANGE;
  const auto& methods = bench_methods();
  io::Geometry geometry;
  skewmag_status st = io::geometry_from_spec(o.geometry.c_str(), 3, &geometry, err);
  if (st != SKEWMAG_OK) return st;

  struct Item {
    std::string name;
    bool clean, perturbed;
  };
  std::vector<Item> items;
  for (const auto& n : o.clean) items.push_back({n, true, false});
  for (const auto& n : o.perturbed) items.push_back({n, false, true});
  for (const auto& n : o.extra) items.push_back({n, false, false});
  for (const Item& it : items)
    if (!find_scenario(it.name)) {
      if (err) err->set(0, "unknown scenario '%s'", it.name.c_str());
      return SKEWMAG_ERR_INVALID_ARGUMENT;
    }

  BenchResult r;
  r.clean.resize(methods.size());
  r.perturbed.resize(methods.size());
  const double total = static_cast<double>(items.size() * static_cast<std::size_t>(o.runs));
  double done = 0.0;
  std::vector<io::Record> records;
  for (const Item& it : items) {
    BenchScenario bs;
    bs.name = it.name;
    bs.pooled_clean = it.clean;
    bs.pooled_perturbed = it.perturbed;
    bs.per_method.resize(methods.size());
    double dist_sq = 0.0;
    std::size_t dist_n = 0;
    for (int run = 0; run < o.runs; ++run) {
      const std::uint64_t seed = o.seed + static_cast<std::uint64_t>(run);
      SimulationSpec spec;
      if ((st = make_scenario(it.name, seed, geometry, &spec)) != SKEWMAG_OK) return st;
      if (o.duration_s > 0.0) spec.duration_s = o.duration_s;
      records.clear();
      simulate(spec, seed, [&](const io::Record& rec) {
        records.push_back(rec);
        return true;
      });
      skewmag_calibration cal[SKEWMAG_MAX_SENSORS];
      for (int k = 0; k < geometry.sensors; ++k) cal[k] = exact_calibration(spec, seed, k);
      const skewmag_calibration* cals = o.calibrated ? cal : nullptr;
      for (const io::Record& rec : records) {
        dist_sq += rec.disturbance_ref_ut * rec.disturbance_ref_ut;
        ++dist_n;
        if (rec.disturbance_ref_ut > bs.disturbance_max_ut) bs.disturbance_max_ut = rec.disturbance_ref_ut;
      }
      for (std::size_t m = 0; m < methods.size(); ++m) {
        if (methods[m].ahrs_baseline) {
          io::HeadingErrorStats s;
          if ((st = run_ahrs_baseline(records, geometry, cals, AhrsBaselineParams{}, &s)) != SKEWMAG_OK)
            return st;
          bs.per_method[m].merge(s);
          if (it.clean) r.clean[m].merge(s);
          if (it.perturbed) r.perturbed[m].merge(s);
          continue;
        }
        io::ReplayOptions ro;
        ro.use_gyro = methods[m].gyro;
        ro.calibrations = cals;
        ro.method = methods[m].method;
        ro.window = methods[m].window;
        ro.geometry = geometry;
        ro.reference_field_ut = spec.scene.earth.total_ut;
        ro.reference_inclination_deg = spec.scene.earth.inclination_deg;
        io::Replayer rp;
        if ((st = rp.init(ro, geometry.sensors)) != SKEWMAG_OK) return st;
        for (const io::Record& rec : records)
          if ((st = rp.step(rec, nullptr)) != SKEWMAG_OK) return st;
        bs.per_method[m].merge(rp.stats());
        if (it.clean) r.clean[m].merge(rp.stats());
        if (it.perturbed) r.perturbed[m].merge(rp.stats());
      }
      done += 1.0;
      if (progress) progress(done / total);
    }
    bs.disturbance_rms_ut = dist_n ? std::sqrt(dist_sq / static_cast<double>(dist_n)) : 0.0;
    r.scenarios.push_back(std::move(bs));
  }
  *out = std::move(r);
  return SKEWMAG_OK;
}

}  // namespace skewmag::sim
