// Shared by the driver-room tests: a simulated bus with chips fed by a
// settable constant field, and helpers over the C API.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>

#include "skewmag/skewmag.h"

namespace skewmag_test {

struct ConstField {
  double b[3] = {20.0, -5.0, 40.0};
  static void fn(void* ctx, double, double out[3]) {
    const auto* f = static_cast<const ConstField*>(ctx);
    for (int i = 0; i < 3; ++i) out[i] = f->b[i];
  }
};

class SimBusFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(skewmag_simbus_create(&bus), SKEWMAG_OK);
    transport.struct_size = sizeof transport;
    ASSERT_EQ(skewmag_simbus_transport(bus, &transport), SKEWMAG_OK);
    skewmag_simchip_config_default(&chip);
  }
  void TearDown() override {
    for (skewmag_ak8963* d : devs)
      if (d) skewmag_ak8963_destroy(d);
    skewmag_simbus_destroy(bus);
  }
  void add_chip(std::uint8_t addr) {
    ASSERT_EQ(skewmag_simbus_add_chip(bus, addr, ConstField::fn, &field, &chip), SKEWMAG_OK);
  }
  skewmag_ak8963* make_dev(std::uint8_t addr, const skewmag_ak8963_config* cfg = nullptr) {
    skewmag_ak8963_config c;
    skewmag_ak8963_config_default(&c);
    skewmag_ak8963* d = nullptr;
    EXPECT_EQ(skewmag_ak8963_create(cfg ? cfg : &c, &transport, addr, &d), SKEWMAG_OK);
    for (skewmag_ak8963*& slot : devs)
      if (!slot) {
        slot = d;
        break;
      }
    return d;
  }
  std::uint8_t reg(std::uint8_t addr, std::uint8_t r) {
    std::uint8_t v = 0xEE;
    EXPECT_EQ(transport.read_regs(transport.ctx, addr, r, &v, 1), SKEWMAG_OK);
    return v;
  }
  skewmag_status write(std::uint8_t addr, std::uint8_t r, std::uint8_t v) {
    return transport.write_reg(transport.ctx, addr, r, v);
  }
  void sleep(std::uint32_t us) { transport.sleep_us(transport.ctx, us); }
  std::uint64_t now() { return transport.now_us(transport.ctx); }
  skewmag_simchip_stats chip_stats(std::uint8_t addr) {
    skewmag_simchip_stats s;
    s.struct_size = sizeof s;
    EXPECT_EQ(skewmag_simbus_chip_stats(bus, addr, &s), SKEWMAG_OK);
    return s;
  }
  skewmag_ak8963_stats dev_stats(const skewmag_ak8963* d) {
    skewmag_ak8963_stats s;
    s.struct_size = sizeof s;
    EXPECT_EQ(skewmag_ak8963_get_stats(d, &s), SKEWMAG_OK);
    return s;
  }
  static skewmag_ak8963_sample sample() {
    skewmag_ak8963_sample s;
    s.struct_size = sizeof s;
    return s;
  }
  double asa_factor(int axis) const { return (chip.asa[axis] - 128) / 256.0 + 1.0; }

  skewmag_simbus* bus = nullptr;
  skewmag_transport transport{};
  skewmag_simchip_config chip{};
  ConstField field;
  skewmag_ak8963* devs[8] = {};
};

}  // namespace skewmag_test
