// Shared body of the driftlab/driftsim main(): included once by each tool's main.cpp. The runner of
// command.hpp: every subcommand runs through run_command(), so exceptions map to one message format and
// one exit code each.
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>

#include "command.hpp"
#include "driftwatch_version.hpp"
#include "io/input_error.hpp"
#include "io/usage_error.hpp"

namespace driftwatch::host {
namespace {

int print_version(const char* tool) {
  std::printf("%s %s\n", tool, DRIFTWATCH_VERSION);
  return std::fflush(stdout) == 0 ? exit_code::kOk : exit_code::kFailure;
}

int run_command(const char* tool, const Command& c, int argc, char** argv) {
  try {
    return c.run(argc, argv);
  } catch (const cli::VersionRequest&) {
    return print_version(tool);
  } catch (const io::UsageError& e) {
    if (e.what()[0] == '\0') {
      std::fputs(c.usage != nullptr ? c.usage : c.summary, stdout);
      return exit_code::kOk;
    }
    std::fprintf(stderr, "%s %s: %s\n(%s %s --help for usage)\n", tool, c.name, e.what(), tool, c.name);
    return exit_code::kUsage;
  } catch (const io::InputError& e) {
    std::fprintf(stderr, "%s %s: %s\n", tool, c.name, e.what());
    return exit_code::kFailure;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s %s: out of memory\n", tool, c.name);
    return exit_code::kFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s %s: %s\n", tool, c.name, e.what());
    return exit_code::kFailure;
  } catch (...) {
    std::fprintf(stderr, "%s %s: internal error (an exception that is not a std::exception)\n", tool, c.name);
    return exit_code::kFailure;
  }
}

}  // namespace

int dispatch(const char* tool, int argc, char** argv) {
  const CommandTable& t = command_table();
  auto usage = [&](std::FILE* f) {
    std::fprintf(f, "usage: %s COMMAND [options]   (%s COMMAND --help for its options, --version)\ncommands:\n", tool,
                 tool);
    for (std::size_t i = 0; i < t.count; ++i) std::fprintf(f, "  %-10s %s\n", t.items[i].name, t.items[i].summary);
  };
  if (argc < 2) {
    usage(stderr);
    return exit_code::kUsage;
  }
  if (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    usage(stdout);
    return exit_code::kOk;
  }
  if (std::strcmp(argv[1], "--version") == 0) return print_version(tool);
  for (std::size_t i = 0; i < t.count; ++i) {
    if (std::strcmp(argv[1], t.items[i].name) == 0) return run_command(tool, t.items[i], argc - 1, argv + 1);
  }
  std::fprintf(stderr, "%s: unknown command '%s'\n", tool, driftwatch::io::printable(argv[1]).c_str());
  usage(stderr);
  return exit_code::kUsage;
}
}  // namespace driftwatch::host
