// Report directories and gnuplot for the host tools' plots: the directory made with its parents, and a
// gnuplot script run in it whose PNGs appear complete or not at all (io/output_file.hpp's rule for the
// files a tool writes itself). gnuplot must be on PATH (Debian gnuplot-nox, pngcairo terminal).
// Host code (std::string, fork/exec).
#pragma once

#include <string>
#include <vector>

namespace driftwatch::io {

// Creates `dir` and its missing parents (mode 0777 before umask). False if one cannot be made.
bool make_dirs(const std::string& dir);

// True when `gnuplot` can be started (a search of PATH, nothing is run).
bool have_gnuplot();

// Runs `gnuplot SCRIPT` with `dir` as its working directory. The script writes each of `outputs` (names in
// dir) as NAME.part; when gnuplot exits 0 and every NAME.part exists, each is renamed onto NAME, else every
// NAME.part is removed and no NAME is touched. Returns "" or what went wrong (gnuplot's stderr is shown).
std::string run_gnuplot(const std::string& dir, const std::string& script, const std::vector<std::string>& outputs);

}  // namespace driftwatch::io
