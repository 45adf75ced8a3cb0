// Noise identification on synthetic power-law structure functions (closed forms independent of the
// rule's own model), on drift, and on invalid input.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>
#include <vector>

#include "stats/noise_alpha.hpp"
#include "stats/noise_id.hpp"
#include "test_data.hpp"
#include "math_constants.hpp"

using namespace driftwatch::stats;

namespace {

// D^N(m) up to a constant, per noise type, from closed forms:
//  white angle  D^N = C(2N, N) q^2                                         (docs/paper.md closed forms)
//  flicker angle D^2 ∝ 1.038 + 3 ln(2 pi f_h tau), f_h = 1/(2 tau0)       (NIST SP 1065 Table 3, AVAR of
//               flicker PM; used for every order: the ln-slope is what matters)
//  white rate   D^N ∝ tau; flicker rate D^N ∝ tau^2; rate random walk D^N ∝ tau^3
double synthetic_sf(int alpha, double m) {
  switch (alpha) {
    case 2: return 6.0;
    case 1: return 1.038 + 3.0 * std::log(driftwatch::kPi * m);
    default: return std::pow(m, 1.0 - alpha);
  }
}

}  // namespace

TEST_CASE("noise identification recovers alpha from synthetic power-law slopes", "[stats][noise_id]") {
  for (unsigned order = 1; order <= 4; ++order) {
    for (int alpha = 2; alpha >= -2; --alpha) {
      if (!alpha_admissible(alpha, order)) continue;
      for (double m = 1; m <= (1 << 22); m *= 2) {
        const double a = synthetic_sf(alpha, m);
        const double b = synthetic_sf(alpha, 2 * m);
        const SlopeId id = identify_from_slope(order, m, a, 2 * m, b);
        CAPTURE(order, alpha, m, id.slope);
        CHECK(id.alpha == alpha);
        CHECK_FALSE(id.drift);
        CHECK(alpha_from_sf_slope(order, 2 * m, b, m, a) == alpha);  // argument order does not matter
      }
    }
  }
}

TEST_CASE("noise identification tolerates a modest slope error", "[stats][noise_id]") {
  // A slope error of +-0.3 (a few-percent error on D at each of two octave points) still identifies
  // the alpha <= 0 types.
  for (int alpha = 0; alpha >= -2; --alpha) {
    for (double err : {-0.3, 0.3}) {
      const double m = 64;
      const double a = synthetic_sf(alpha, m);
      const double b = synthetic_sf(alpha, 2 * m) * std::pow(2.0, err);
      CAPTURE(alpha, err);
      CHECK(alpha_from_sf_slope(3, m, a, 2 * m, b) == alpha);
    }
  }
}

TEST_CASE("drift and non-stationary noise are flagged, not mistaken for a noise", "[stats][noise_id]") {
  // A rate ramp adds tau^4 to D^2 (Eq. 8): slope 4 > 2N - 1/2.
  SlopeId id = identify_from_slope(2, 100, 1e8, 200, 16e8);
  CHECK(id.drift);
  CHECK(id.alpha == -2);
  // Bias instability in D^1 (slope 2, not stationary for N = 1): flagged, alpha clamped to 0.
  id = identify_from_slope(1, 10, 100, 20, 400);
  CHECK(id.drift);
  CHECK(id.alpha == 0);
  // The same noise in D^2 is fine.
  id = identify_from_slope(2, 10, 100, 20, 400);
  CHECK_FALSE(id.drift);
  CHECK(id.alpha == -1);
}

TEST_CASE("noise identification rejects invalid input", "[stats][noise_id]") {
  CHECK(alpha_from_sf_slope(2, 1, 0.0, 2, 1.0) == kAlphaUnknown);
  CHECK(alpha_from_sf_slope(2, 1, -1.0, 2, 1.0) == kAlphaUnknown);
  CHECK(alpha_from_sf_slope(2, 1, 1.0, 1, 1.0) == kAlphaUnknown);
  CHECK(alpha_from_sf_slope(2, 1, std::nan(""), 2, 1.0) == kAlphaUnknown);
  CHECK(alpha_from_sf_slope(0, 1, 1.0, 2, 1.0) == kAlphaUnknown);
  CHECK(alpha_from_sf_slope(5, 1, 1.0, 2, 1.0) == kAlphaUnknown);
}

TEST_CASE("identify_ladder assigns one alpha per tau from its neighbours", "[stats][noise_id]") {
  // White angle up to m = 16, then white rate dominating: D = 6 + m/4 (a mixture, as a real gyro).
  double m[12];
  double sf[12];
  int alpha[12];
  for (int i = 0; i < 12; ++i) {
    m[i] = std::ldexp(1.0, i);
    sf[i] = 6.0 + m[i] / 4.0;
  }
  identify_ladder(2, m, sf, 12, alpha);
  CHECK(alpha[0] == 2);
  CHECK(alpha[1] == 2);
  CHECK(alpha[11] == 0);
  CHECK(alpha[10] == 0);
  int one[1];
  identify_ladder(2, m, sf, 1, one);
  CHECK(one[0] == kAlphaUnknown);
}

TEST_CASE("theoretical slopes", "[stats][noise_id]") {
  CHECK(sf_slope_theory(0, 2, 10) == 1.0);
  CHECK(sf_slope_theory(-2, 3, 10) == 3.0);
  CHECK(sf_slope_theory(2, 1, 10) == 0.0);
  CHECK(std::isnan(sf_slope_theory(-1, 1, 10)));
  CHECK(std::fabs(sf_slope_theory(1, 1, 1) - 4.0 / 6.0) < 1e-12);
}

// ---- On real and reference data: the slope rule against the alpha Stable32 printed (lag-1 ACF method).


namespace {

struct Ladder {
  std::vector<double> m, sf;
  std::vector<int> stable32_alpha;
};

// D^N up to a constant from a Stable32 deviation file: D^N ∝ m^2 sigma^2 (tau0 cancels in the slope).
Ladder read_ladder(const std::string& path) {
  Ladder l;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double af = 0, tau = 0, n = 0, lo = 0, sig = 0, hi = 0;
    int alpha = 0;
    if (!(ls >> af >> tau >> n >> alpha >> lo >> sig >> hi)) continue;
    l.m.push_back(af);
    l.sf.push_back(af * af * sig * sig);
    l.stable32_alpha.push_back(alpha);
  }
  return l;
}

std::vector<int> identify(unsigned order, const Ladder& l) {
  std::vector<int> a(l.m.size());
  identify_ladder(order, l.m.data(), l.sf.data(), l.m.size(), a.data());
  return a;
}

}  // namespace

TEST_CASE("slope noise-ID on Stable32 reference records", "[stats][noise_id][data]") {
  {
    // PHASE.DAT is white rate (NBS14 white FM): every tau of OADEV, and OHDEV up to m = 64 (m = 128
    // has 7 EDF: the slope is noise there).
    DRIFTWATCH_REQUIRE_DATA(oadev, "allantools-phasedat/phase_dat_oadev_octave.txt");
    DRIFTWATCH_REQUIRE_DATA(ohdev, "allantools-phasedat/phase_dat_ohdev_octave.txt");
    const Ladder a = read_ladder(oadev);
    const Ladder h = read_ladder(ohdev);
    const std::vector<int> ia = identify(2, a);
    const std::vector<int> ih = identify(3, h);
    for (std::size_t i = 0; i < ia.size(); ++i) CHECK(ia[i] == kAlphaWhiteRate);
    for (std::size_t i = 0; i + 1 < ih.size(); ++i) CHECK(ih[i] == kAlphaWhiteRate);
  }
  {
    // Keysight TIC noise floor: white angle from 1 s to 1 ks (PROVENANCE.md), as Stable32 says too.
    DRIFTWATCH_REQUIRE_DATA(path, "allantools-keysight53230a-tic/tic_oadev.txt");
    const Ladder l = read_ladder(path);
    const std::vector<int> id = identify(2, l);
    for (std::size_t i = 0; i < l.m.size(); ++i) {
      if (l.m[i] > 1024) continue;
      CAPTURE(l.m[i]);
      CHECK(id[i] == kAlphaWhiteAngle);
      CHECK(l.stable32_alpha[i] == kAlphaWhiteAngle);
    }
  }
  {
    // Simulated flicker-rate ("pink") record, flat Allan deviation up to m = 64: flicker rate. Stable32's
    // ACF method prints -2 for m = 2..32 here; the slope rule gives the generating noise.
    DRIFTWATCH_REQUIRE_DATA(path, "allantools-pink-frequency/s32_oadev_octave.txt");
    const Ladder l = read_ladder(path);
    const std::vector<int> id = identify(2, l);
    for (std::size_t i = 0; i < l.m.size(); ++i) {
      if (l.m[i] > 32) continue;
      CAPTURE(l.m[i], l.stable32_alpha[i]);
      CHECK(id[i] == kAlphaFlickerRate);
    }
  }
  // Agreement with Stable32's printed alpha over all seven files (reported, not asserted: the two
  // methods differ where white and flicker angle mix, e.g. the GPS record).
  const char* files[][2] = {{"allantools-phasedat/phase_dat_oadev_octave.txt", "2"},
                            {"allantools-phasedat/phase_dat_ohdev_octave.txt", "3"},
                            {"allantools-gps/stable32_OADEV_octave.txt", "2"},
                            {"allantools-gps/stable32_OHDEV_octave.txt", "3"},
                            {"allantools-keysight53230a-tic/tic_oadev.txt", "2"},
                            {"allantools-keysight53230a-tic/tic_ohdev.txt", "3"},
                            {"allantools-pink-frequency/s32_oadev_octave.txt", "2"}};
  int agree = 0;
  int total = 0;
  for (const auto& f : files) {
    DRIFTWATCH_REQUIRE_DATA(path, f[0]);
    const Ladder l = read_ladder(path);
    const std::vector<int> id = identify(static_cast<unsigned>(f[1][0] - '0'), l);
    for (std::size_t i = 0; i < id.size(); ++i) {
      agree += (id[i] == l.stable32_alpha[i]) ? 1 : 0;
      ++total;
    }
  }
  WARN("slope noise-ID agrees with Stable32's printed alpha at " << agree << " of " << total << " taus");
}
