// SF -> PSD inverse: exact power-law SFs give back nu and the level; mixtures give a piecewise law.
#include <catch2/catch.hpp>
#include <cmath>

#include "model/rate_psd.hpp"
#include "model/structure_function.hpp"
#include "psd/inverse.hpp"

using namespace driftwatch;
using model::Component;

TEST_CASE("inverse PSD recovers arw, bias instability and rrw levels and slopes") {
  struct Case {
    Component c;
    double p;
    double nu;
  } cases[] = {{Component::kArw, 2e-4, 0.0}, {Component::kBiasInstability, 1e-5, 1.0}, {Component::kRrw, 1e-6, 2.0}};
  for (const Case& k : cases) {
    model::SfPoint pts[16];
    std::size_t n = 0;
    const double p[model::kMaxParams] = {k.p, 0};
    for (unsigned order = 2; order <= 4; ++order) {
      for (double tau : {1.0, 2.0, 4.0, 8.0}) {
        pts[n].order = order;
        pts[n].tau_s = tau;
        pts[n].sf = model::component_sf(k.c, p, order, tau).value;
        pts[n].edf = 200.0;
        ++n;
      }
    }
    psd::PsdSegment seg[8];
    const std::size_t ns = psd::estimate_psd(pts, n, 1.0, seg, 8);
    REQUIRE(ns == 3);
    for (std::size_t i = 0; i < ns; ++i) {
      CAPTURE(model::info(k.c).name, i);
      REQUIRE(seg[i].valid);
      CHECK(seg[i].nu == Approx(k.nu).margin(1e-4));
      const double truth = model::rate_psd(k.c, p, seg[i].omega_ref_rad_s, 0.0);
      CHECK(seg[i].psd_ref == Approx(truth).epsilon(1e-3));
      CHECK(seg[i].nu_stderr > 0.0);
      CHECK(seg[i].ln_psd_stderr > 0.0);
      CHECK(seg[i].chi2 < 1e-6);
    }
  }
}

TEST_CASE("inverse PSD: white angle regime and a white-rate -> rrw transition") {
  model::SfPoint pts[12];
  std::size_t n = 0;
  model::Params m;
  m.set(Component::kArw, 1e-4);
  m.set(Component::kRrw, 1e-7);
  for (double tau : {1.0, 10.0, 1e4, 1e6}) {
    pts[n].order = 2;
    pts[n].tau_s = tau;
    pts[n].sf = model::model_sf(m, 2, tau).value;
    pts[n].edf = 100.0;
    ++n;
  }
  psd::PsdSegment seg[4];
  REQUIRE(psd::estimate_psd(pts, n, 1.0, seg, 4) == 3);
  CHECK(seg[0].nu == Approx(0.0).margin(0.01));
  CHECK(seg[2].nu == Approx(2.0).margin(0.05));
  // White angle: flat D.
  model::SfPoint wa[2];
  for (int i = 0; i < 2; ++i) {
    wa[i].order = 2;
    wa[i].tau_s = i == 0 ? 1.0 : 2.0;
    wa[i].sf = 6.0 * 1e-8;
    wa[i].edf = 1000.0;
  }
  psd::PsdSegment s1;
  REQUIRE(psd::estimate_psd(wa, 2, 0.5, &s1, 1) == 1);
  CHECK(s1.white_angle);
  CHECK(s1.psd_ref == Approx(s1.omega_ref_rad_s * s1.omega_ref_rad_s * 1e-8 * 0.5));
}
