#include "feed/feeder.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "protocol/ari.hpp"
#include "math_constants.hpp"

namespace driftwatch::feed {

namespace {


std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

}  // namespace

const char* to_string(FaultKind k) {
  switch (k) {
    case FaultKind::kDrop: return "drop";
    case FaultKind::kDuplicate: return "dup";
    case FaultKind::kReorder: return "reorder";
    case FaultKind::kCorrupt: return "corrupt";
    case FaultKind::kBurst: return "burst";
    case FaultKind::kSilence: return "silence";
    case FaultKind::kStuck: return "stuck";
  }
  return "?";
}

Feeder::Feeder(const FeedConfig& config) : config_(config) {
  if (config_.axes < 1 || config_.axes > 3) {
    throw std::invalid_argument("feed: axes = " + std::to_string(config_.axes) + ", expected 1..3");
  }
  if (!(config_.rate_hz > 0.0) || !std::isfinite(config_.rate_hz)) {
    throw std::invalid_argument("feed: rate_hz must be a positive number of Hz");
  }
  if (!(config_.rate_lsb_rad_s > 0.0) || !std::isfinite(config_.rate_lsb_rad_s)) {
    throw std::invalid_argument("feed: rate_lsb_rad_s must be a positive number of rad/s");
  }
  if (config_.format != FrameFormat::kNativeRate && config_.format != FrameFormat::kNativeAngle &&
      config_.format != FrameFormat::kAri) {
    throw std::invalid_argument("feed: unknown frame format");
  }
  const FaultSpec& f = config_.faults;
  for (double p : {f.drop, f.dup, f.reorder, f.corrupt, f.burst}) {
    if (!(p >= 0.0 && p <= 1.0)) throw std::invalid_argument("feed: fault probability outside 0..1");
  }
  if (f.drop + f.dup + f.reorder + f.corrupt > 1.0) throw std::invalid_argument("feed: fault probabilities sum above 1");
  if (f.burst > 0.0 && f.burst_frames == 0) throw std::invalid_argument("feed: burst length 0");

  const double period = 1e9 / config_.rate_hz;
  const double rounded = std::round(period);
  if (rounded >= 1.0 && std::fabs(period - rounded) <= 1e-9 * period) period_ns_ = static_cast<std::uint64_t>(rounded);

  std::uint64_t s = f.seed;
  for (std::uint64_t& w : rng_) w = splitmix64(s);

  for (const TimeWindow& w : f.silence) silence_.push_back({index_at(w.start_s), index_at(w.start_s + w.length_s), false, 0});
  for (const TimeWindow& w : f.stuck) stuck_.push_back({index_at(w.start_s), index_at(w.start_s + w.length_s), false, 0});
}

std::uint64_t Feeder::time_ns(std::uint64_t index) const {
  if (period_ns_ != 0) return index * period_ns_;
  return static_cast<std::uint64_t>(std::llround(static_cast<double>(index) * 1e9 / config_.rate_hz));
}

// First sample index with t = index / rate_hz >= t_s (an exact product counts as reached).
std::uint64_t Feeder::index_at(double t_s) const {
  const double x = t_s * config_.rate_hz;
  const double r = std::round(x);
  if (std::fabs(x - r) <= 1e-9 * std::fmax(1.0, std::fabs(x))) return static_cast<std::uint64_t>(r);
  return static_cast<std::uint64_t>(std::ceil(x));
}

std::uint64_t Feeder::next_u64() {  // xoshiro256** (Blackman & Vigna 2018)
  const std::uint64_t result = rotl(rng_[1] * 5, 7) * 9;
  const std::uint64_t t = rng_[1] << 17;
  rng_[2] ^= rng_[0];
  rng_[3] ^= rng_[1];
  rng_[1] ^= rng_[2];
  rng_[0] ^= rng_[3];
  rng_[2] ^= t;
  rng_[3] = rotl(rng_[3], 45);
  return result;
}

double Feeder::uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

std::size_t Feeder::add_log(const FaultEvent& e) {
  log_.push_back(e);
  cancelled_.push_back(false);
  return log_.size() - 1;
}

std::vector<FaultEvent> Feeder::log() const {
  std::vector<FaultEvent> out;
  out.reserve(log_.size());
  for (std::size_t i = 0; i < log_.size(); ++i) {
    if (!cancelled_[i]) out.push_back(log_[i]);
  }
  return out;
}

bool Feeder::any_held() const { return held_[0].active || held_[1].active || held_[2].active; }

void Feeder::release_held(std::uint8_t stream, std::vector<TimedFrame>& out) {
  Held& h = held_[stream];
  if (!h.active) return;
  out.push_back(h.frame);  // in its own place after all: not a reorder
  ++frames_out_;
  cancelled_[h.log_index] = true;
  h.active = false;
  force_clean_[stream] = false;
}

void Feeder::emit_sample_frame(TimedFrame tf, std::uint8_t stream, std::vector<TimedFrame>& out) {
  const FaultSpec& f = config_.faults;
  if (force_clean_[stream]) {  // the partner of a reorder: intact, then the held frame after it
    force_clean_[stream] = false;
    out.push_back(tf);
    Held& h = held_[stream];
    h.frame.time_ns = tf.time_ns;
    out.push_back(h.frame);
    frames_out_ += 2;
    h.active = false;
    return;
  }
  const std::uint8_t log_axis = config_.format == FrameFormat::kAri ? kAllAxes : tf.axis;
  if (burst_left_ > 0) {
    --burst_left_;
    add_log({FaultKind::kBurst, tf.sample_index, log_axis, 1});
    return;
  }
  if (f.burst > 0.0 && !any_held() && uniform() < f.burst) {
    burst_left_ = f.burst_frames - 1;
    add_log({FaultKind::kBurst, tf.sample_index, log_axis, 1});
    return;
  }
  if (f.drop > 0.0 || f.dup > 0.0 || f.reorder > 0.0 || f.corrupt > 0.0) {
    const double u = uniform();
    double edge = f.drop;
    if (u < edge) {
      add_log({FaultKind::kDrop, tf.sample_index, log_axis, 1});
      return;
    }
    edge += f.dup;
    if (u < edge) {
      add_log({FaultKind::kDuplicate, tf.sample_index, log_axis, 1});
      out.push_back(tf);
      out.push_back(tf);
      frames_out_ += 2;
      return;
    }
    edge += f.reorder;
    if (u < edge) {
      Held& h = held_[stream];
      h.active = true;
      h.frame = tf;
      h.log_index = add_log({FaultKind::kReorder, tf.sample_index, log_axis, 1});
      force_clean_[stream] = true;
      return;
    }
    edge += f.corrupt;
    if (u < edge) {
      add_log({FaultKind::kCorrupt, tf.sample_index, log_axis, 1});
      if (config_.format == FrameFormat::kAri) {
        tf.frame.dlc = 7;  // ARI has no CRC: a truncated frame is the corruption a receiver can see
        tf.frame.data[7] = 0;
      } else {
        const auto bit = static_cast<unsigned>(next_u64() % 64);
        tf.frame.data[bit / 8] = static_cast<std::uint8_t>(tf.frame.data[bit / 8] ^ (1u << (bit % 8)));
      }
    }
  }
  out.push_back(tf);
  ++frames_out_;
}

void Feeder::push(const Sample& sample, std::vector<TimedFrame>& out) {
  if (sample.index != next_index_) {
    throw std::invalid_argument("feed: sample index " + std::to_string(sample.index) + ", expected " +
                                std::to_string(next_index_) + " (indices must be consecutive from 0)");
  }
  ++next_index_;
  const std::uint64_t index = sample.index;
  const std::uint64_t t = time_ns(index);
  const unsigned axes = config_.axes;

  for (unsigned a = 0; a < axes; ++a) angle_[a] += sample.rate_counts[a];  // the sensor keeps measuring

  bool silent = false;
  for (WindowState& w : silence_) {
    if (index < w.first || index >= w.end) continue;
    silent = true;
    if (!w.logged) {
      w.logged = true;
      w.log_index = add_log({FaultKind::kSilence, index, kAllAxes, 0});
    }
    ++log_[w.log_index].count;
  }
  if (silent) {
    for (std::uint8_t s = 0; s < 3; ++s) release_held(s, out);
    return;
  }

  // Values the sensor outputs for this sample.
  std::int32_t rate[3] = {};
  std::uint32_t angle[3] = {};
  bool sat[3] = {};
  for (unsigned a = 0; a < axes; ++a) {
    std::int32_t c = sample.rate_counts[a];
    sat[a] = sample.saturated[a];
    if (config_.format == FrameFormat::kNativeRate) {
      if (c > protocol::kNativeRateMax) {
        c = protocol::kNativeRateMax;
        sat[a] = true;
      } else if (c < protocol::kNativeRateMin) {
        c = protocol::kNativeRateMin;
        sat[a] = true;
      }
    }
    rate[a] = c;
    angle[a] = static_cast<std::uint32_t>(static_cast<std::uint64_t>(angle_[a]) & protocol::kSequenceMask);
  }

  bool stuck = false;
  for (WindowState& w : stuck_) {
    if (index < w.first || index >= w.end) continue;
    if (!stuck && !in_stuck_) {  // entering: the sensor freezes on this sample's output
      for (unsigned a = 0; a < axes; ++a) {
        stuck_rate_[a] = rate[a];
        stuck_angle_[a] = angle[a];
        stuck_sat_[a] = sat[a];
      }
    }
    stuck = true;
    if (!w.logged) {
      w.logged = true;
      w.log_index = add_log({FaultKind::kStuck, index, kAllAxes, 0});
    }
    ++log_[w.log_index].count;
  }
  in_stuck_ = stuck;
  if (stuck) {
    for (unsigned a = 0; a < axes; ++a) {
      rate[a] = stuck_rate_[a];
      angle[a] = stuck_angle_[a];
      sat[a] = stuck_sat_[a];
    }
  }

  const auto seq = static_cast<std::uint32_t>(index & protocol::kSequenceMask);
  if (config_.format == FrameFormat::kAri) {
    protocol::AngularRateInfo m;
    m.source_address = config_.source_address;
    for (unsigned a = 0; a < 3; ++a) {
      if (a >= axes) {
        m.rate_state[a] = protocol::AriRateState::kNotAvailable;
        m.figure_of_merit[a] = protocol::Level::kNotAvailable;
        continue;
      }
      const double deg_s = static_cast<double>(rate[a]) * config_.rate_lsb_rad_s * 180.0 / kPi;
      double counts = std::round(deg_s * 128.0);
      bool clipped = false;
      if (counts > protocol::kAriRateCountsMax) {
        counts = protocol::kAriRateCountsMax;
        clipped = true;
      } else if (counts < protocol::kAriRateCountsMin) {
        counts = protocol::kAriRateCountsMin;
        clipped = true;
      }
      m.rate_counts[a] = static_cast<std::int32_t>(counts);
      m.figure_of_merit[a] = (sat[a] || clipped) ? protocol::Level::kDegraded : protocol::Level::kNominal;
    }
    TimedFrame tf;
    tf.time_ns = t;
    tf.sample_index = index;
    tf.axis = kAllAxes;
    if (protocol::encode(m, tf.frame) != protocol::EncodeStatus::kOk) {
      throw std::logic_error("feed: ARI encode failed at sample " + std::to_string(index));
    }
    emit_sample_frame(tf, 0, out);
  } else {
    for (unsigned a = 0; a < axes; ++a) {
      protocol::NativeSample m;
      m.kind = config_.format == FrameFormat::kNativeRate ? protocol::NativeKind::kRate : protocol::NativeKind::kAngle;
      m.axis = static_cast<std::uint8_t>(a);
      m.rate_counts = rate[a];
      m.angle_counts = angle[a];
      m.sequence = seq;
      m.saturated = sat[a];
      m.source_address = config_.source_address;
      TimedFrame tf;
      tf.time_ns = t;
      tf.sample_index = index;
      tf.axis = static_cast<std::uint8_t>(a);
      if (protocol::encode(m, tf.frame) != protocol::EncodeStatus::kOk) {
        throw std::logic_error("feed: native encode failed at sample " + std::to_string(index));
      }
      emit_sample_frame(tf, static_cast<std::uint8_t>(a), out);
    }
    if (config_.info_every != 0 && index % config_.info_every == 0) {
      protocol::NativeSensorInfo info;
      info.temperature = sample.temperature;
      info.sequence = seq;
      info.counter = info_counter_;
      info.source_address = config_.source_address;
      info_counter_ = static_cast<std::uint8_t>((info_counter_ + 1u) & 0x0Fu);
      TimedFrame tf;
      tf.time_ns = t;
      tf.sample_index = index;
      tf.axis = kAllAxes;
      if (protocol::encode(info, tf.frame) != protocol::EncodeStatus::kOk) {
        throw std::logic_error("feed: sensor info encode failed at sample " + std::to_string(index));
      }
      out.push_back(tf);
      ++frames_out_;
    }
  }
}

void Feeder::finish(std::vector<TimedFrame>& out) {
  for (std::uint8_t s = 0; s < 3; ++s) release_held(s, out);
}

}  // namespace driftwatch::feed
