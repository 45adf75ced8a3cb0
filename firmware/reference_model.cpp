#include "reference_model.hpp"

#include <cmath>
#include <exception>

#include "modelio/model_file.hpp"
#include "regular_file.hpp"

namespace driftwatch::firmware {
namespace {

void take(const modelio::ModelFile& f, model::Params& out, ReferenceQuality* quality) {
  out = f.params;
  if (quality == nullptr) return;
  *quality = ReferenceQuality{};
  for (std::size_t c = 0; c < model::kComponentCount; ++c) {
    for (std::size_t k = 0; k < model::kMaxParams; ++k) {
      const bool weak_stderr = f.has_stderr[c][k] && !(f.stderr_si[c][k] < std::fabs(f.params.value[c][k]));
      quality->poorly_constrained[c][k] = f.unresolved[c][k] || weak_stderr;
    }
  }
}

}  // namespace

// The one model-file reader of the project (common/modelio); its exceptions stop here and become a message.
std::string parse_reference_model(const std::string& text, const std::string& where, model::Params& out, ReferenceQuality* quality) {
  try {
    take(modelio::parse_model(text, where), out, quality);
  } catch (const std::exception& e) {
    return std::string("model ") + e.what();
  }
  return "";
}

std::string load_reference_model(const std::string& path, model::Params& out, ReferenceQuality* quality) {
  std::string text;
  const std::string why = read_regular_file(path, kMaxModelBytes, text);
  if (!why.empty()) return "model " + path + ": " + why;
  return parse_reference_model(text, path, out, quality);
}

}  // namespace driftwatch::firmware
