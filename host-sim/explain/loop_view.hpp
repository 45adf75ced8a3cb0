// The control-loop view of a drift model (paper §III), on one documented example loop. The prediction is
// core/loop's (loop::loop_effect: Eq. 20 final value, Eq. 21 with 1/(2 pi), docs/paper.md note 4); this file
// only fixes the loop and measures the record's own error through it.
//
// Example loop: an attitude estimate that integrates the gyro and is corrected by an absolute reference
// (star tracker, GNSS heading) through a second-order loop of natural frequency w_n = 2 pi f_n and damping
// zeta. The error of the estimate is the drift angle high-passed by
//     H(s) = s^2 / (s^2 + 2 zeta w_n s + w_n^2),   Y(s) = Phi(s) H(s)                   (Eq. 19)
// so m_YD = a2 / w_n^2 for a rate ramp, 0 for a bias and a bias step (type 2, Eq. 20), and sigma2_YR integrates
// the model's rate PSD through |H|^2 / w^2 over all frequencies (core/loop), plus each sinusoid's line.
// Measured: the record's angle (tau0 * cumulative sum of the rates) through the Tustin (bilinear)
// discretisation of H at tau0, mean square of the output after a settling time of 10 / (zeta w_n).
#pragma once

#include <vector>

#include "loop/loop.hpp"
#include "loop/transfer_function.hpp"
#include "model/components.hpp"

namespace driftwatch::explain {

struct LoopSpec {
  double natural_hz = 0.05;  // f_n
  double zeta = 0.7071;
};

struct LoopPrediction {
  loop::LoopStatus status = loop::LoopStatus::kOk;
  double sigma2_random_rad2 = 0.0;  // sigma2_YR (Eq. 21)
  double mean_rad = 0.0;            // m_YD (Eq. 20)
  double ms_rad2() const { return sigma2_random_rad2 + mean_rad * mean_rad; }
};

// H(s) of the example loop (descending powers: {1, 0, 0} / {1, 2 zeta w_n, w_n^2}).
loop::TransferFunction example_loop(const LoopSpec& spec);

// core/loop's prediction for a model on the example loop (NaN where the status is not ok).
LoopPrediction predict_loop(const model::Params& params, const LoopSpec& spec, double tau0_s);

// Mean square of the loop output (rad^2) when driven by the measured rates (rad/s). Samples flagged invalid
// (valid[k] == false) are replaced by the previous rate (only for this view). NaN if the record is shorter
// than three settling times.
double measured_loop_ms(const std::vector<double>& rate_rad_s, const std::vector<bool>& valid, const LoopSpec& spec,
                        double tau0_s);

}  // namespace driftwatch::explain
