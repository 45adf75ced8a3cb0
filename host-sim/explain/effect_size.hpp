// Effect size z of a component added to a record: by how many standard deviations of its own estimate the
// component lifts ln D^N above a base at its most visible point,
//     z = max over points of ln(1 + E_c / D_base) / sd,   sd = sqrt(2 / edf),   edf ~ count / (N m)
// (the rough EDF of a full-overlap estimate, Eq. 3-5, with count increments of span N m). E_c is the
// component's expected measured D^N on this record (expected_sf.hpp). The base is either a model's expected
// D^N (the synthetic hidden-effect suite, expected_record_sf) or a measured record's own D^N (effects hidden
// in measured data, `driftsim inject`): there, z is the lift over the untouched record's own scatter.
// z = 3: barely detectable; z = 100: dominant (docs/validation.md).
//
// Units: any one rate unit U throughout (SI in the suite): p in U-based units (components.hpp with rad/s
// read as U), base sf in (U s)^2. D^N is quadratic in every amplitude, so nothing depends on which U.
// Cost: O(points) evaluations of expected_component_sf per effect_size; amplitude_for_effect makes 80.
#pragma once

#include <cstdint>

#include "explain/expected_sf.hpp"
#include "explain/record_sf.hpp"
#include "model/components.hpp"

namespace driftwatch::explain {

// z of component c with parameters p over `base` (points with sf > 0; order, m, count as record_sf gives).
double effect_size(model::Component c, const double* p, const RecordSf& base);

// The amplitude p[0] > 0 whose effect size is z, the shape parameters p[1] (beta, f, the step's time; ignored
// for one-parameter components) and p[2] (a resonance's f0) held: bisection in ln p[0] over [e^-40, e^10]
// (z grows with p[0]^2).
double amplitude_for_effect(model::Component c, double shape_param, double z, const RecordSf& base,
                            double shape_param2 = 0.0);

// The expected D^N of a model on the half-octave ladder of a record of `samples` at tau0_s, as record_sf
// would lay it out (count = samples + 1 - N m): the base of the synthetic suite.
RecordSf expected_record_sf(const model::Params& params, std::uint64_t samples, double tau0_s);

}  // namespace driftwatch::explain
