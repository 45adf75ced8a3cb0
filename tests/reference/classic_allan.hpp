// The classic Allan read-offs of one column of a gzipped CSV recording, computed from the raw file (gzip -dc, not
// driftwatch's reader or estimator), as scripts/classic-allan.py does. Shared by the reference tests that compare
// driftlab fit and driftlab characterise with the classic reading.
#pragma once

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace driftwatch::testing {

// The classic Allan read-offs of one column, computed here from the raw file (gzip -dc, not driftwatch's
// reader or estimator), as scripts/classic-allan.py does: sigma(1 s) with every overlapping term, sigma_min on
// a 10-per-decade tau grid from 1 s to T/9 with terms at a stride of max(1, m/16).
struct Classic {
  double sigma_1s = 0.0;   // input unit (deg/s)
  double sigma_min = 0.0;
};
inline Classic classic_allan(const std::string& gz, std::size_t column, double tau0) {
  FILE* p = ::popen(("gzip -dc '" + gz + "'").c_str(), "r");
  REQUIRE(p != nullptr);
  std::vector<double> x{0.0};
  char line[512];
  bool header = true;
  while (std::fgets(line, sizeof line, p) != nullptr) {
    if (header) {
      header = false;
      continue;
    }
    const char* c = line;
    for (std::size_t k = 0; k < column; ++k) c = std::strchr(c, ',') + 1;
    x.push_back(x.back() + std::strtod(c, nullptr) * tau0);
  }
  ::pclose(p);
  auto adev = [&](std::size_t m, std::size_t stride) {
    double acc = 0.0;
    std::size_t n = 0;
    for (std::size_t k = 0; k + 2 * m < x.size(); k += stride) {
      const double d = x[k + 2 * m] - 2.0 * x[k + m] + x[k];
      acc += d * d;
      ++n;
    }
    const double tau = static_cast<double>(m) * tau0;
    return std::sqrt(acc / (2.0 * tau * tau * static_cast<double>(n)));
  };
  Classic c;
  c.sigma_1s = adev(static_cast<std::size_t>(std::lround(1.0 / tau0)), 1);
  c.sigma_min = HUGE_VAL;
  const double t_max = static_cast<double>(x.size() - 1U) * tau0 / 9.0;
  for (int j = 0; std::pow(10.0, j / 10.0) <= t_max; ++j) {
    const auto m = static_cast<std::size_t>(std::lround(std::pow(10.0, j / 10.0) / tau0));
    c.sigma_min = std::fmin(c.sigma_min, adev(m, std::max<std::size_t>(1, m / 16)));
  }
  return c;
}

}  // namespace driftwatch::testing
