// driftlab loop: the effect of a drift model on a control loop (paper §III): the steady-state mean error
// m_YD by the final value theorem (Eq. 18-20), the random error sigma_YR by Eq. 21 (with 1/(2 pi)) and
// sigma_Y = sqrt(sigma_YR^2 + m_YD^2), for H(s) from the drift angle to the loop output (core/loop).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/argv.hpp"
#include "cli/value.hpp"
#include "command.hpp"
#include "loop/loop.hpp"
#include "io/input_error.hpp"
#include "io/output_file.hpp"
#include "io/usage_error.hpp"
#include "modelio/model_file.hpp"

namespace driftwatch::host {
namespace {

const char* const kUsage =
    "usage: driftlab loop --model FIT.json --num 'b0 b1 ...' --den 'a0 a1 ...' [--tau0 S] [--json]\n"
    "  --model F   model file (driftlab fit --json, or {\"arw\":{\"N\":1e-4},...}), SI units\n"
    "  --num, --den  coefficients of H(s) in descending powers of s, as MATLAB's tf ('1 0' / '1 2' is\n"
    "              s/(s+2)); H is the transfer function from the drift angle to the loop output\n"
    "  --tau0 S    sample period (needed only when the model has white_angle: its band edge pi/tau0)\n"
    "  --json      {\"m_yd\":..., \"sigma_yr\":..., \"sigma_y\":...} in rad (null where unbounded, see \"status\")\n";

using driftwatch::io::UsageError;

std::vector<double> coefficients(const std::string& opt, const std::string& s) {
  std::vector<double> out;
  std::string cur;
  auto flush = [&]() {
    if (cur.empty()) return;
    char* end = nullptr;
    const double v = std::strtod(cur.c_str(), &end);
    if (end != cur.c_str() + cur.size() || !std::isfinite(v)) {
      throw UsageError(opt + ": '" + driftwatch::io::printable(cur) + "' is not a finite number");
    }
    out.push_back(v);
    cur.clear();
  };
  for (char c : s) {
    if (c == ' ' || c == ',' || c == '\t' || c == '[' || c == ']') {
      flush();
    } else {
      cur += c;
    }
  }
  flush();
  if (out.empty()) throw UsageError(opt + " expects coefficients, e.g. '1 2'");
  if (out.size() > loop::kMaxDegree + 1U) throw UsageError(opt + ": degree above " + std::to_string(loop::kMaxDegree));
  return out;
}

int run(int argc, char** argv) {
  std::string model_path;
  std::string num_s;
  std::string den_s;
  double tau0_s = 0.0;
  bool json = false;
  cli::parse(argc, argv,
             {cli::value_option("--model", [&](const std::string& v) { model_path = v; }),
              cli::value_option("--num", [&](const std::string& v) { num_s = v; }),
              cli::value_option("--den", [&](const std::string& v) { den_s = v; }),
              cli::value_option("--tau0", [&](const std::string& v) { tau0_s = cli::parse_positive("--tau0", v); }),
              cli::flag_option("--json", [&] { json = true; })});
  if (model_path.empty()) throw UsageError("missing --model FILE");
  if (num_s.empty() || den_s.empty()) throw UsageError("missing --num or --den");
  const std::vector<double> num = coefficients("--num", num_s);
  const std::vector<double> den = coefficients("--den", den_s);
  loop::TransferFunction h;
  const loop::TfStatus ts = loop::make_transfer_function(num.data(), num.size(), den.data(), den.size(), h);
  if (ts != loop::TfStatus::kOk) throw UsageError(std::string("H(s): ") + loop::to_string(ts));
  const modelio::ModelFile mf = modelio::read_model_file(model_path);
  const loop::LoopEffect e = loop::loop_effect(h, mf.params, tau0_s);
  if (e.mean.status == loop::LoopStatus::kUnstable || e.random.status == loop::LoopStatus::kUnstable) {
    throw std::runtime_error(std::string("H(s): ") + loop::to_string(loop::LoopStatus::kUnstable));
  }
  if (e.random.status == loop::LoopStatus::kNeedsTau0) {
    throw UsageError("the model has white_angle: give --tau0 S (its band edge is pi/tau0)");
  }
  if (e.mean.status == loop::LoopStatus::kBadModel || e.random.status == loop::LoopStatus::kBadModel) {
    throw std::runtime_error(model_path + ": " + loop::to_string(loop::LoopStatus::kBadModel));
  }
  const bool mean_ok = e.mean.status == loop::LoopStatus::kOk;
  const bool rand_ok = e.random.status == loop::LoopStatus::kOk;
  // A finite model can still overflow double in Eq. 20-21 (N = 1e308 squared): an error, never "inf" with
  // status ok.
  const bool finite = (!mean_ok || std::isfinite(e.m_yd_rad)) && (!rand_ok || std::isfinite(e.sigma_yr_rad)) &&
                      (!(mean_ok && rand_ok) || std::isfinite(e.sigma_y_rad));
  if (!finite) {
    throw std::runtime_error(model_path + ": the loop error is not a finite number in double precision (m_YD " +
                             std::to_string(e.m_yd_rad) + ", sigma_YR " + std::to_string(e.sigma_yr_rad) +
                             " rad): the model's parameters are out of range");
  }
  const std::string culprit = e.random.culprit == model::Component::kCount ? "" : model::info(e.random.culprit).name;
  if (json) {
    nlohmann::ordered_json j;
    j["m_yd"] = mean_ok ? nlohmann::ordered_json(e.m_yd_rad) : nlohmann::ordered_json(nullptr);
    j["sigma_yr"] = rand_ok ? nlohmann::ordered_json(e.sigma_yr_rad) : nlohmann::ordered_json(nullptr);
    j["sigma_y"] = mean_ok && rand_ok ? nlohmann::ordered_json(e.sigma_y_rad) : nlohmann::ordered_json(nullptr);
    j["unit"] = "rad";
    j["status"] = {{"m_yd", mean_ok ? "ok" : "unbounded"},
                   {"sigma_yr", rand_ok ? "ok" : "unbounded (" + culprit + ")"}};
    j["zeros_at_origin_minus_poles"] = e.mean.zeros_net;
    std::printf("%s\n", j.dump(1).c_str());
  } else {
    std::printf("H(s) = num/den, %d net zero(s) at the origin; model %s\n", e.mean.zeros_net, model_path.c_str());
    if (mean_ok) {
      std::printf("  m_YD     %.6g rad   (Eq. 20, steady-state mean error)\n", e.m_yd_rad);
    } else {
      std::printf("  m_YD     unbounded  (Eq. 20: the loop has too few zeros at the origin for the polynomial drift)\n");
    }
    if (rand_ok) {
      std::printf("  sigma_YR %.6g rad   (Eq. 21 with 1/2pi)\n", e.sigma_yr_rad);
    } else {
      std::printf("  sigma_YR unbounded  (Eq. 21 diverges for %s: the loop passes its low-frequency power)\n", culprit.c_str());
    }
    if (mean_ok && rand_ok) {
      std::printf("  sigma_Y  %.6g rad   (sqrt(sigma_YR^2 + m_YD^2))\n", e.sigma_y_rad);
    } else {
      std::printf("  sigma_Y  unbounded\n");
    }
  }
  driftwatch::io::finish_stdout();
  return 0;
}

}  // namespace

DRIFTWATCH_COMMAND(loop, "control-loop effect of a drift model (m_YD, sigma_YR, sigma_Y; paper section III)", kUsage, run);

}  // namespace driftwatch::host
