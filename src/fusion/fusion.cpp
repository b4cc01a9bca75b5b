#include "fusion/fusion.hpp"

#include <new>
#include <type_traits>

#include "fusion/engine.hpp"

namespace skewmag::fusion {

struct EngineOps {
  std::size_t size;
  std::size_t align;
  std::size_t (*ring_bytes)(const Settings&);
  void* (*construct)(void* memory, const Settings&, void* ring);
  void (*set_transform)(void*, int, const double (&)[3][3], const double (&)[3]);
  void (*reset)(void*);
  void (*update)(void*, const skewmag_sample_set&, skewmag_output&);
  void (*last_output)(const void*, skewmag_output&);
};

namespace {

template <typename S, int N>
constexpr EngineOps make_ops() {
  using E = Engine<S, N>;
  return EngineOps{
      sizeof(E),
      alignof(E),
      [](const Settings& s) { return E::ring_bytes(s); },
      [](void* memory, const Settings& s, void* ring) -> void* {
        E* e = new (memory) E;
        e->init(s, ring);
        return e;
      },
      [](void* e, int k, const double (&a)[3][3], const double (&h)[3]) {
        static_cast<E*>(e)->set_transform(k, a, h);
      },
      [](void* e) { static_cast<E*>(e)->reset(); },
      [](void* e, const skewmag_sample_set& in, skewmag_output& out) {
        static_cast<E*>(e)->update(in, out);
      },
      [](const void* e, skewmag_output& out) { static_cast<const E*>(e)->last_output(out); },
  };
}

// A firmware image compiles only the engine it runs (each Engine<S, N> is a
// few KiB of flash; double is soft-float on a Cortex-M4F):
// SKEWMAG_ENGINE_FLOAT_ONLY and SKEWMAG_ENGINE_SENSORS=n leave the others out,
// and the C API refuses their configurations with ERR_UNSUPPORTED.
template <typename S, int N>
constexpr bool engine_built() {
#ifdef SKEWMAG_ENGINE_FLOAT_ONLY
  if (!std::is_same<S, float>::value) return false;
#endif
#ifdef SKEWMAG_ENGINE_SENSORS
  if (N != SKEWMAG_ENGINE_SENSORS) return false;
#endif
  return true;
}

template <typename S, int N>
constexpr EngineOps ops_if_built() {
  if constexpr (engine_built<S, N>()) return make_ops<S, N>();
  else return EngineOps{};
}

template <typename S>
constexpr EngineOps kOps[kMaxSensors + 1] = {
    {}, {}, ops_if_built<S, 2>(), ops_if_built<S, 3>(), ops_if_built<S, 4>(),
    ops_if_built<S, 5>(), ops_if_built<S, 6>(), ops_if_built<S, 7>(), ops_if_built<S, 8>()};

const EngineOps* ops_for(const Settings& s) {
  return s.use_float ? &kOps<float>[s.sensors] : &kOps<double>[s.sensors];
}

}  // namespace

bool Fusion::supported(const Settings& s) { return ops_for(s)->size != 0; }

EngineLayout Fusion::layout(const Settings& s) {
  const EngineOps* ops = ops_for(s);
  return EngineLayout{ops->size, ops->align, ops->ring_bytes(s)};
}

void Fusion::attach(const Settings& s, void* engine_memory, void* ring_memory) {
  settings_ = s;
  for (auto& c : calibration_) c = Calibration{};
  ops_ = ops_for(s);
  engine_ = ops_->construct(engine_memory, s, ring_memory);
  for (int k = 0; k < s.sensors; ++k) push_transform(k);
}

void Fusion::set_calibration(int sensor, const Calibration& c) {
  calibration_[sensor] = c;
  push_transform(sensor);
}

// A = mounting · misalignment · soft_iron, composed once in double.
void Fusion::push_transform(int k) {
  const Calibration& c = calibration_[k];
  double ms[3][3];
  double a[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      ms[i][j] = 0.0;
      for (int l = 0; l < 3; ++l) ms[i][j] += c.misalignment[i][l] * c.soft_iron[l][j];
    }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      a[i][j] = 0.0;
      for (int l = 0; l < 3; ++l) a[i][j] += settings_.mounting[k][i][l] * ms[l][j];
    }
  ops_->set_transform(engine_, k, a, c.hard_iron);
}

void Fusion::reset() { ops_->reset(engine_); }

void Fusion::update(const skewmag_sample_set& in, skewmag_output& out) { ops_->update(engine_, in, out); }

void Fusion::last_output(skewmag_output& out) const { ops_->last_output(engine_, out); }

}  // namespace skewmag::fusion
