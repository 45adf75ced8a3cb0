// The named component sets (fit.hpp: paper_set, all_set, sensor_set) and which components the fit can fit.
#include "fit/fit.hpp"

namespace driftwatch::fit {

using model::Component;

ComponentSet paper_set() {
  ComponentSet s;
  s.add(Component::kBias);
  s.add(Component::kArw);
  s.add(Component::kGmAngle);
  return s;
}

ComponentSet all_set() {
  ComponentSet s;
  s.add(Component::kWhiteAngle);
  s.add(Component::kArw);
  s.add(Component::kBiasInstability);
  s.add(Component::kRrw);
  s.add(Component::kBias);
  s.add(Component::kRamp);
  return s;
}

ComponentSet sensor_set() {
  ComponentSet s;
  s.add(Component::kFilteredArw);
  s.add(Component::kBiasInstability);
  s.add(Component::kRrw);
  s.add(Component::kBias);
  return s;
}

bool fittable(Component c) { return c != Component::kBiasStep && c != Component::kCount; }

}  // namespace driftwatch::fit
