// Predictive band of each D^N(tau) by Monte Carlo of a fitted model: `runs` records of the same length,
// rate and LSB as the measurement from host-sim/sim (sim::Synth, exact generators; quantised to the record's
// LSB like the sensor), each put through the same estimator (record_sf.hpp). Per point (N, m):
// center = mean of ln D over the runs, sd = their standard deviation; the band is center +- z sd (ln D of an
// overlapping structure-function estimate is close to normal for EDF >~ 5; for the top taus, where it is
// skewed, the normal band is a little narrow on the low side). Runs are spread over `threads` threads
// (parallel.hpp); run r uses seed `seed + r`, so a band is reproducible whatever the thread count. The
// replicas are drawn as BandOptions::draws says.
// Simulation conventions matching expected_sf.hpp: flicker poles from 1/T (flicker_low_hz = 1 / T); rrw
// starts at rate 0.
// Cost: runs * (synthesis + batch_sf) / threads; docs/benchmarks.md has the measured figures.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "explain/record_sf.hpp"
#include "model/components.hpp"
#include "sim/synth.hpp"

namespace driftwatch::explain {

struct Band {
  std::vector<double> center_ln;  // per point of the measurement, ln rad^2
  std::vector<double> sd_ln;      // per point; NaN where fewer than 3 runs gave the point
  unsigned runs = 0;
  std::vector<std::vector<double>> replica_ln;  // [run][point] ln D of each replica (NaN: no estimate)
};

// The chi2 of the band's own replicas against center_ln and per-point sd `sd_ln` (e.g. the band's sd with a
// floor): its mean and variance over the runs, i.e. what chi2 a correct model gives on these points, with
// their correlations (the replicas carry them). Points with a non-finite sd or replica value are left out
// of that replica. In-sample (center and band sd from the same runs), so slightly narrow for few runs.
struct ReplicaChi2 {
  double mean = 0.0;
  double var = 0.0;
  unsigned runs = 0;
};
ReplicaChi2 replica_chi2(const Band& band, const std::vector<double>& sd_ln);

struct BandOptions {
  unsigned runs = 50;
  unsigned threads = 2;
  std::uint64_t seed = 1;
  double lsb_rad_s = 0.0;  // quantisation of the simulated rate (0: none)
  // How the replicas are drawn (sim/synth.hpp): kFast (ziggurat normals, merged flicker innovations, the
  // two-cell filtered_arw) by default; kReference, the bits of driftsim's generators, which explain's
  // thresholds were calibrated with, costs ~7x the CPU. The same law either way; on the validation seeds
  // the same 137/140 identifications, but 8/200 false positives on controls against 2/200 (docs/validation.md).
  sim::DrawMode draws = sim::DrawMode::kFast;
  // Called after each finished run with (runs finished, runs), from the worker that ran it (progress).
  std::function<void(unsigned, unsigned)> on_run;
};

// The same statistic as record_sf (Eq. 3-5, full overlap, all samples valid) straight from the core
// estimator's block path (Estimator::push_block), without record_sf's intervals and noise identification:
// used for the Monte Carlo replicas; tests/explain checks it against record_sf.
RecordSf batch_sf(const std::vector<std::int64_t>& counts, const std::vector<std::uint32_t>& m_list, double lsb_rad_s,
                  double tau0_s);

// The generator's parameters for a fitted model: the fitted bias a1 is the record's mean deterministic
// rate (expected_sf.hpp), so the generator's initial rate is a1 - a2 T / 2 (ramp) - size (T - at) / T (step).
model::Params to_sim_params(const model::Params& fitted, double duration_s);

// Band at the points of `meas` (matched by order and m).
Band monte_carlo_band(const model::Params& params, const RecordSf& meas, const BandOptions& options);

}  // namespace driftwatch::explain
