// The configuration the daemon's unit tests start from: the vcan tests' (tests/vcan/common.sh) in memory, and
// their nominal reference model (tests/vcan/model_nominal.json). Each test changes what it is about.
#pragma once

#include <cstddef>
#include <cstdint>

#include "config.hpp"
#include "health/flags.hpp"
#include "model/components.hpp"

namespace driftwatch::testing {

// 1 kHz, 1e-6 rad/s per count, the ladder to max_m 1 024 with a 4 096-point live window, the checks at m = 4
// (arw), 64 (bias_instability), 512 (rrw, ramp), 1 (bias), blocks of 500 samples, the ramp and bias bands.
inline firmware::DaemonConfig vcan_daemon_config(unsigned axes) {
  firmware::DaemonConfig c;
  c.axes = axes;
  c.rate_hz = 1000.0;
  c.rate_lsb_rad_s = 1e-6;
  c.model_file = "(in memory)";
  c.max_m = 1024;
  c.live_window_points = 4096;
  c.arw_m = 4;
  c.bias_instability_m = 64;
  c.rrw_m = 512;
  c.ramp_m = 512;
  c.bias_m = 1;
  c.monitor.block_samples = 500;
  c.monitor.ramp_rad_s2 = health::AbsBand{2e-4, 8e-4};
  c.monitor.bias_rad_s = health::AbsBand{2e-3, 5e-3};
  return c;
}

// The vcan tests' hysteresis: drift flags raise after 3 blocks, data flags after 1, all clear after 4.
inline void set_vcan_hysteresis(firmware::DaemonConfig& c) {
  for (std::size_t i = 0; i < health::kFlagCount; ++i)
    c.monitor.hysteresis[i] = health::HysteresisConfig{i < health::kFirstDataFlag ? std::uint16_t{3} : std::uint16_t{1}, 4};
}

inline model::Params nominal_model() {
  model::Params p;
  p.set(model::Component::kBias, 1e-3);
  p.set(model::Component::kArw, 1e-4);
  p.set(model::Component::kRrw, 1e-6);
  return p;
}

}  // namespace driftwatch::testing
