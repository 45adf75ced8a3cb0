// driftlab explain: given a measured record, show what the drift model gets wrong, name the cause, extend the
// model and measure the gain. Pipeline (docs/explain.md has the reasoning, docs/validation.md the calibration):
//  1. D^N(tau), N = 1..3, of the record (record_sf.hpp, the core estimator).
//  2. Fit the baseline (default: the paper's model, Eq. 14: bias + arw + gm_angle; sf_fit.hpp, i.e. core/fit), Monte Carlo band
//     of the fitted model (band.hpp), refit with the band's sd and bias as weights.
//  3. Misfit: every run of adjacent taus (per order) where ln D leaves center +- z sd_total,
//     sd_total = sqrt(sd_MC^2 + sd_floor^2) (the floor covers model approximations such as the finite-record
//     terms of expected_sf.hpp), with its direction and factor.
//  4. Causes: each candidate component is added to the model and fitted (the fits run on opt.threads); the one with the lowest BIC wins if
//     it lowers BIC by more than min_delta_bic (calibrated on control records, docs/explain.md) and the baseline
//     misfits; competing explanations are scored side by side (candidates); a bias_step, which the
//     structure functions alone cannot tell from the record's wander (rrw, flicker, a slow gm_rate: all add
//     tau^3-like rises in D^2 and D^3), is named only when it is localised in time (step_locator.hpp: a
//     local step far beyond the record's own second increments), and then in their place; gm_rate and rrw are
//     refitted with their own Monte Carlo bands, and gm_rate is named only when that chi2 is gm_over_rrw_chi2
//     below rrw's and beta T >= gm_min_correlation_times. A named sinusoid's f comes from the rate's
//     periodogram (periodogram.hpp); a resonance starts from the rate's Welch band (f0 at its centroid, beta
//     from its width, sigma from its excess power) and is named over the sinusoid only by ResonanceVsTone.
//     filtered_arw (the sensor's output filter) replaces arw when added; when
//     it and gm_rate at its beta cap both pass, the one with the lower chi2 over the first octaves is named
//     (FilterVsGm). Greedy: up to max_causes, stopping when the model with the
//     causes so far leaves no misfit in its own Monte Carlo band (the next candidates are fitted with that
//     band's sd and bias). After each cause the baseline's gm_angle is dropped when removing it costs less
//     than min_delta_bic in BIC (GmAngleReview): its white part would split the one white rate.
//  5. The extended model gets its own band; its remaining misfit is reported.
//  6. Gain: two-fold hold-out (fit one half, predict the other's D^2 and D^3; metric: geometric mean over
//     the two folds of the mean over points of
//     [(ln D - ln E - b) / sd]^2, sd and b of the half from the full record's band scaled by sqrt(2) and 2;
//     D^1 is left out because it carries the record's turn-on bias, docs/paper.md note 7, which no model
//     predicts from another record),
//     AIC/BIC deltas on the full record, and the loop view (loop_view.hpp, i.e. core/loop).
// Errors (too short, constant data, no valid samples): std::runtime_error with one clear message; no causes.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "explain/band.hpp"
#include "explain/loop_view.hpp"
#include "explain/periodogram.hpp"
#include "explain/record_sf.hpp"
#include "explain/sf_fit.hpp"
#include "explain/step_locator.hpp"
#include "fit/verdict.hpp"
#include "model/components.hpp"
#include "sf/estimator.hpp"

namespace driftwatch::explain {

struct ExplainOptions {
  std::vector<model::Component> baseline{model::Component::kBias, model::Component::kArw,
                                         model::Component::kGmAngle};
  std::vector<model::Component> candidates{model::Component::kRamp,    model::Component::kWhiteAngle,
                                           model::Component::kGmRate,  model::Component::kBiasInstability,
                                           model::Component::kRrw,     model::Component::kSinusoid,
                                           model::Component::kBiasStep, model::Component::kFilteredArw,
                                           model::Component::kResonance};
  unsigned mc_runs = 50;
  unsigned threads = 2;
  std::uint64_t seed = 1;
  double z_band = 2.576;          // 99 % two-sided per point
  double sd_floor = 0.01;         // ln units
  double min_delta_bic = 40.0;    // calibrated on controls (docs/explain.md)
  double gm_over_rrw_chi2 = 55.0; // own-band chi2 by which gm_rate must beat rrw (docs/explain.md)
  double gm_min_correlation_times = 15.0;  // beta T a named gm_rate needs (else: rrw)
  unsigned max_causes = 3;
  bool holdout = true;
  bool extended_band = true;      // Monte Carlo band of the extended model too
  sim::DrawMode band_draws = sim::DrawMode::kFast;  // the bands' replicas (band.hpp, BandOptions::draws)
  LoopSpec loop;
  // Called with the stage's name and the fraction of it done, from any thread (e.g. io::Progress::update);
  // empty: no progress. Output never depends on it.
  std::function<void(const std::string& stage, double fraction)> progress;
};

struct ExplainInput {
  std::vector<std::int64_t> counts;        // rate counts
  std::vector<sf::SampleStatus> status;    // empty: all valid
  double lsb_rad_s = 0.0;                  // rad/s per count
  double tau0_s = 0.0;
  std::string name;                        // for messages
};

struct Misfit {
  unsigned order = 0;
  double tau_lo_s = 0.0;
  double tau_hi_s = 0.0;
  bool above = true;
  double factor = 1.0;   // D_measured / D_band_center at the most extreme point of the run
  double max_abs_z = 0.0;
  std::size_t points = 0;
};

struct ModelView {
  ModelFit fit;
  std::vector<double> center_ln;  // band center per point (ln E + b)
  std::vector<double> sd_ln;      // sd_total per point
  double chi2_dof = 0.0;          // with this model's own band
  std::vector<Misfit> misfit;
  // The verdict (fit/verdict.hpp) on this band: chi2/dof against the band replicas' own chi2 distribution.
  fit::Verdict verdict = fit::Verdict::kOk;
  std::string status = "ok";      // "misfit", "unresolved:gm_angle.alpha", ...
  double chi2_dof_limit = 0.0;
  double chi2_edof = 0.0;
};

struct Candidate {
  model::Component component{};
  bool ok = false;
  double chi2 = 0.0;
  double bic = 0.0;
  double delta_bic = 0.0;  // baseline BIC - candidate BIC (> 0: better)
  model::Params params;
  SpectralPeak peak;      // sinusoid: the periodogram peak whose f was held (found = false: f from the fit)
  double f_sf_hz = 0.0;   // sinusoid: the structure functions' own f (grid search and fit)
  bool f0_fitted = false; // resonance: f0 fitted within +-FWHM of the band's centroid (else held there)
};

struct Cause {
  model::Component component{};
  double params[model::kMaxParams] = {};
  double stderr_si[model::kMaxParams] = {};
  std::string evidence;
  double delta_bic = 0.0;
};

struct LoopView {
  LoopSpec spec;
  double measured_ms_rad2 = 0.0;
  LoopPrediction baseline;
  LoopPrediction extended;
};

struct Gain {
  double holdout_baseline = 0.0;
  double holdout_extended = 0.0;
  double holdout_first_to_second_baseline = 0.0;
  double holdout_first_to_second_extended = 0.0;
  double aic_delta = 0.0;  // AIC(extended) - AIC(baseline): negative = extended better
  double bic_delta = 0.0;
  LoopView loop;
};

struct StepEstimate {
  double at_s = 0.0;
  double size_rad_s = 0.0;
};

// Decision rule filtered_arw vs gm_rate at its beta cap (explain.cpp, decide_filter_vs_gm): both bend the
// first octaves, the output filter by averaging the white rate, gm_rate by a correlation of about two
// samples that trades against arw. The one whose fit leaves the smaller chi2 over the first octaves
// (tau <= first_octaves_tau_s, every order) is named.
struct FilterVsGm {
  bool tested = false;
  model::Component winner{};
  double chi2_first_filter = 0.0;  // chi2 over the first octaves' points, filtered_arw candidate's fit
  double chi2_first_gm = 0.0;      // the same for gm_rate's fit
  std::size_t points = 0;          // points in the first octaves (all orders)
  double first_octaves_tau_s = 0.0;
  double delta_bic_filter = 0.0;   // each candidate's BIC drop against the current model
  double delta_bic_gm = 0.0;
  double gm_beta = 0.0;            // gm_rate's fitted beta [1/s] (at its cap: >= kGmAtCapFraction x 0.5/tau0)
  double filter_window_s = 0.0;    // filtered_arw's T = 1 / inv_T [s]
};

// Review of the baseline's gm_angle against the extended model (explain.cpp, review_gm_angle), after each
// cause: gm_angle's rate PSD (Eq. 13 times omega^2) is 2 sigma^2 alpha omega^2 / (omega^2 + alpha^2), white
// above alpha, so beside the white rate (arw or filtered_arw) the one physical white rate is split between the
// two, and beside a gm_rate at the same rate the three trade (gm_angle + gm_rate at one rate is white rate
// plus a gm_rate). gm_angle stays only when removing it raises BIC by at least min_delta_bic, the bar every
// cause clears to enter; otherwise it is dropped and the model refitted without it, so the white rate's N is
// the model's one white-rate density.
struct GmAngleReview {
  unsigned after_cause = 0;         // 1: after the first cause, ...
  bool dropped = false;
  double chi2_with = 0.0;           // the extended model's chi2 with gm_angle, on the current band
  double chi2_without = 0.0;        // refitted without it, same band
  double delta_bic = 0.0;           // BIC(without) - BIC(with): what removing it costs
  double alpha_per_s = 0.0;         // its fitted alpha; 1/alpha against the longest tau
  double tau_max_s = 0.0;
  double white_share = 0.0;         // 2 sigma^2 alpha / (N^2 + 2 sigma^2 alpha): its share of the white rate above alpha
  double white_n_with = 0.0;        // the white rate's N with gm_angle [rad/s^0.5]
  double white_n_without = 0.0;     // N refitted without it
  std::string evidence;             // the sentence (also in the notes)
};

// Decision rule resonance vs sinusoid (explain.cpp, decide_resonance_vs_tone, and review_tone after each cause):
// a resonance of small beta is a line (beta -> 0: a sinusoid of random phase, amplitude sigma sqrt 2), so the
// two are nested, and the angle's structure functions barely tell them apart (the width shows at tau ~ 1/beta,
// where the white rate dominates D^N). A resonance is named only when (a) the rate's Welch band is wider than
// a line (periodogram.hpp resonance_start: at least kBandMinBins bins at half power; else the candidate is
// not fitted at all), (b) the band's half-power width beta / pi (held in the fit) spans at least
// kResonanceMinWidthBins Welch bins 1 / (L tau0) (L <= n / 8, so at least 8 / T: narrower, the width is below
// what the record resolves) and (c) the sinusoid does not lower BIC by min_delta_bic more. Otherwise the
// sinusoid is named when it passes, else the next best candidate.
struct ResonanceVsTone {
  bool tested = false;
  model::Component winner{};
  double delta_bic_resonance = 0.0;
  double delta_bic_sinusoid = 0.0;  // 0 when the sinusoid did not pass
  double width_hz = 0.0;            // the band's width beta / pi (held in the fit)
  double resolution_hz = 0.0;       // Welch bin 1 / (L tau0)
  double q = 0.0;                   // pi f0 / beta
};
inline constexpr double kResonanceMinWidthBins = 1.0;

struct ExplainResult {
  RecordSf meas;
  std::vector<double> meas_ci_lo_ln, meas_ci_hi_ln;  // the measurement's own 68 % interval (baseline band sd)
  ModelView baseline;
  ModelView extended;
  std::vector<Candidate> candidates;  // first round, against the baseline
  std::vector<Cause> causes;
  Gain gain;
  StepEstimate change_point;      // the step time and size the fits use: the local step's when localised
  LocalStep local_step;            // the step located in time (step_locator.hpp)
  FilterVsGm filter_vs_gm;         // tested = false: the two did not compete
  ResonanceVsTone resonance_vs_tone;  // tested = false: no resonance passed
  SpectralBand resonance_band;     // the rate's Welch band (band_peak) the resonance candidate starts from
  std::vector<GmAngleReview> gm_angle_review;  // one per cause while gm_angle is in the model
  std::vector<std::string> notes;  // what was decided and why, in order
  double rate_mean_rad_s = 0.0;
};

ExplainResult explain(const ExplainInput& input, const ExplainOptions& options);

// Misfit runs of a measurement against a band (exported for tests).
std::vector<Misfit> find_misfit(const RecordSf& meas, const std::vector<double>& center_ln,
                                const std::vector<double>& sd_ln, double z);

// Least-squares single change point of the rate mean (two-mean model), searched in [5 %, 95 %] of the record.
StepEstimate change_point(const std::vector<double>& rate_rad_s, double tau0_s);

}  // namespace driftwatch::explain
