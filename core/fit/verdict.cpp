#include "fit/verdict.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "stats/chi2.hpp"

namespace driftwatch::fit {
namespace {

double chi2_upper_quantile(double dof) { return stats::chi2_quantile(1.0 - kMisfitP, dof); }

}  // namespace

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::kOk: return "ok";
    case Verdict::kMisfit: return "misfit";
    case Verdict::kNotConverged: return "not_converged";
    case Verdict::kNotSeparable: return "not_separable";
    case Verdict::kUnresolved: return "unresolved";
  }
  return "unknown";
}

double misfit_limit(double scale, double edof) {
  if (!(edof > 0.0) || !(scale > 0.0) || !std::isfinite(edof) || !std::isfinite(scale)) return HUGE_VAL;
  return scale * chi2_upper_quantile(edof) / edof;
}

Verdict judge(FitStatus status, double chi2_dof, double limit, bool any_unresolved) {
  if (std::isfinite(chi2_dof) && chi2_dof > limit) return Verdict::kMisfit;
  if (status == FitStatus::kSingular) return Verdict::kNotSeparable;
  if (status != FitStatus::kOk) return Verdict::kNotConverged;
  return any_unresolved ? Verdict::kUnresolved : Verdict::kOk;
}

Verdict judge(const FitResult& r) {
  bool any = false;
  for (std::size_t i = 0; i < model::kComponentCount; ++i) {
    for (std::size_t k = 0; k < model::kComponents[i].param_count; ++k) any = any || (r.params.present[i] && r.unresolved[i][k]);
  }
  // No dof left: nothing to judge the fit by (chi2 is 0 by construction), so no misfit call.
  return judge(r.status, r.dof > 0U ? r.chi2_dof : 0.0, misfit_limit(r.chi2_scale, r.chi2_edof), any);
}

std::size_t status_text(const FitResult& r, Verdict v, char* buf, std::size_t capacity) {
  char tmp[512];
  std::size_t n = 0;
  auto put = [&](const char* s) {
    const std::size_t len = std::strlen(s);
    for (std::size_t i = 0; i < len; ++i) {
      if (n + i < sizeof tmp - 1U) tmp[n + i] = s[i];
    }
    n += len;
  };
  put(to_string(v));
  if (v == Verdict::kUnresolved) {
    char sep = ':';
    for (std::size_t i = 0; i < model::kComponentCount; ++i) {
      const model::ComponentInfo& ci = model::kComponents[i];
      if (!r.params.present[i]) continue;
      for (std::size_t k = 0; k < ci.param_count; ++k) {
        if (!r.unresolved[i][k]) continue;
        const char s[2] = {sep, '\0'};
        put(s);
        put(ci.name);
        if (ci.param_count > 1U) {
          put(".");
          put(ci.params[k].name);
        }
        sep = ',';
      }
    }
  }
  if (capacity > 0U) {
    const std::size_t w = n < sizeof tmp ? n : sizeof tmp - 1U;
    const std::size_t c = w < capacity - 1U ? w : capacity - 1U;
    std::memcpy(buf, tmp, c);
    buf[c] = '\0';
  }
  return n;
}

}  // namespace driftwatch::fit
