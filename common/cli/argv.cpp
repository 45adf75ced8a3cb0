#include "cli/argv.hpp"

#include <cstring>

#include "cli/printable.hpp"

namespace driftwatch::cli {

void parse(int argc, const char* const* argv, const std::vector<Option>& options, const PositionalHandler& positional) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--") == 0) break;
    if (std::strcmp(argv[i], "--version") == 0) throw VersionRequest();
  }
  std::vector<bool> seen(options.size(), false);
  bool only_positionals = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    const bool looks_like_option = !only_positionals && a.size() > 1U && a[0] == '-';
    if (!looks_like_option) {
      if (!positional) throw UsageError("unexpected argument '" + printable(a) + "'");
      positional(a);
      continue;
    }
    if (a == "--") {
      only_positionals = true;
      continue;
    }
    if (a == "-h" || a == "--help") throw UsageError("");
    std::string value;
    bool inline_value = false;
    if (a.compare(0, 2U, "--") == 0) {
      const std::size_t eq = a.find('=');
      if (eq != std::string::npos) {
        value = a.substr(eq + 1U);
        a.resize(eq);
        inline_value = true;
      }
    }
    std::size_t k = 0;
    while (k < options.size() && a != options[k].name && (options[k].alias.empty() || a != options[k].alias)) ++k;
    if (k == options.size()) throw UsageError("unknown option '" + printable(a) + "'");
    const Option& o = options[k];
    if (seen[k] && !o.repeatable) throw UsageError(printable(o.name) + " given more than once");
    seen[k] = true;
    if (!o.takes_value) {
      if (inline_value) throw UsageError(o.name + " takes no value");
    } else if (!inline_value) {
      if (i + 1 >= argc) throw UsageError(o.name + " needs a value");
      value = argv[++i];
    }
    if (o.handler) o.handler(value);
  }
}

}  // namespace driftwatch::cli
