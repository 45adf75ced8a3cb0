#include "io/gnuplot.hpp"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace driftwatch::io {

bool make_dirs(const std::string& dir) {
  std::string cur;
  std::stringstream ss(dir);
  std::string part;
  if (!dir.empty() && dir[0] == '/') cur = "/";
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    cur += part + "/";
    if (::mkdir(cur.c_str(), 0777) != 0 && errno != EEXIST) return false;
  }
  struct stat st {};
  return ::stat(dir.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool have_gnuplot() {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path != nullptr ? path : "");
  std::string d;
  while (std::getline(ss, d, ':')) {
    const std::string exe = (d.empty() ? std::string(".") : d) + "/gnuplot";
    if (::access(exe.c_str(), X_OK) == 0) return true;
  }
  return false;
}

std::string run_gnuplot(const std::string& dir, const std::string& script, const std::vector<std::string>& outputs) {
  const pid_t pid = ::fork();
  if (pid < 0) return "cannot start gnuplot (fork failed)";
  if (pid == 0) {
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    ::execlp("gnuplot", "gnuplot", script.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0) {
    if (errno != EINTR) return "cannot wait for gnuplot";
  }
  const bool ran = WIFEXITED(st) && WEXITSTATUS(st) == 0;
  bool complete = ran;
  for (const std::string& o : outputs) {
    struct stat s {};
    if (::stat((dir + "/" + o + ".part").c_str(), &s) != 0 || s.st_size == 0) complete = false;
  }
  for (const std::string& o : outputs) {
    const std::string part = dir + "/" + o + ".part";
    if (complete) {
      if (std::rename(part.c_str(), (dir + "/" + o).c_str()) != 0) complete = false;
    } else {
      std::remove(part.c_str());
    }
  }
  if (complete) return "";
  if (WIFEXITED(st) && WEXITSTATUS(st) == 127) return "gnuplot is not on PATH (install gnuplot-nox)";
  return "gnuplot " + script + " in " + dir + " failed (exit " + std::to_string(WIFEXITED(st) ? WEXITSTATUS(st) : -1) +
         "); the plots were not made";
}

}  // namespace driftwatch::io
