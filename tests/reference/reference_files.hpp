// Readers for the published result files in $DRIFTWATCH_DATA (test side only): Stable32 deviation tables
// ("AF Tau # Alpha MinSigma Sigma MaxSigma"), TIE rms tables ("AF Tau # TIErms"), the NBS14 value list,
// and the tolerance "agrees to the printed digits" (half a unit of the last printed digit).
#pragma once

#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace driftwatch::testing {

struct PrintedValue {
  double value = 0.0;
  double half_ulp = 0.0;  // half a unit of the last printed digit
  std::string text;
};

inline PrintedValue printed(const std::string& s) {
  PrintedValue p;
  p.text = s;
  p.value = std::stod(s);
  // Digits after the point in the mantissa, and the exponent.
  const std::size_t e = s.find_first_of("eE");
  const std::string mant = s.substr(0, e);
  const int exp10 = e == std::string::npos ? 0 : std::stoi(s.substr(e + 1U));
  const std::size_t dot = mant.find('.');
  const int frac = dot == std::string::npos ? 0 : static_cast<int>(mant.size() - dot - 1U);
  p.half_ulp = 0.5 * std::pow(10.0, exp10 - frac);
  return p;
}

struct TableRow {
  std::uint32_t m = 0;
  double tau_s = 0.0;
  std::uint64_t count = 0;
  PrintedValue sigma;
  bool has_ci = false;  // 7-column tables with non-zero Min/Max Sigma
  int alpha = 0;        // Stable32's noise identification
  double min_sigma = 0.0;
  double max_sigma = 0.0;
};

// Stable32 tables: sigma is column 5 of 7 (0-based) or column 3 of 4 (TIE rms, MTIE).
inline std::vector<TableRow> read_stable32_table(const std::string& path) {
  std::vector<TableRow> rows;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line.find('#') != std::string::npos) continue;
    std::istringstream ss(line);
    std::vector<std::string> f;
    std::string w;
    while (ss >> w) f.push_back(w);
    if (f.size() != 7U && f.size() != 4U) continue;
    TableRow r;
    r.m = static_cast<std::uint32_t>(std::stoul(f[0]));
    r.tau_s = std::stod(f[1]);
    r.count = std::stoull(f[2]);
    r.sigma = printed(f.size() == 7U ? f[5] : f[3]);
    if (f.size() == 7U) {
      r.alpha = std::stoi(f[3]);
      r.min_sigma = std::stod(f[4]);
      r.max_sigma = std::stod(f[6]);
      r.has_ci = r.min_sigma > 0.0 && r.max_sigma > 0.0;
    }
    rows.push_back(r);
  }
  return rows;
}

struct Nbs14Value {
  std::string dataset;
  std::string statistic;
  std::uint32_t tau = 0;
  PrintedValue value;
};

inline std::vector<Nbs14Value> read_nbs14(const std::string& path) {
  std::vector<Nbs14Value> out;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::size_t start = 0;
    for (int k = 0; k < 4; ++k) {
      const std::size_t c = line.find(',', start);
      f.push_back(line.substr(start, c - start));
      start = c + 1U;
    }
    out.push_back(Nbs14Value{f[0], f[1], static_cast<std::uint32_t>(std::stoul(f[2])), printed(f[3])});
  }
  return out;
}

}  // namespace driftwatch::testing
