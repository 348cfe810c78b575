// Quantiles and atomic writes.
#include "stats.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sys/stat.h>
#include <unistd.h>

namespace app {

double quantile(std::vector<double> samples, double q) {
  if (samples.empty()) return std::nan("");
  std::sort(samples.begin(), samples.end());
  double position = q * double(samples.size() - 1);
  size_t below = size_t(std::floor(position));
  size_t above = std::min(below + 1, samples.size() - 1);
  double fraction = position - double(below);
  return samples[below] * (1.0 - fraction) + samples[above] * fraction;
}

bool writeFileAtomic(const std::string& path, const std::string& content, std::string& error) {
  std::string temporary = path + ".partial-" + std::to_string(getpid());
  std::FILE* file = std::fopen(temporary.c_str(), "wb");
  bool ok = file && std::fwrite(content.data(), 1, content.size(), file) == content.size();
  if (file) ok = std::fclose(file) == 0 && ok;
  if (ok) ok = std::rename(temporary.c_str(), path.c_str()) == 0;
  if (!ok) {
    error = path + ": cannot write (" + std::strerror(errno) + ")";
    std::remove(temporary.c_str());
  }
  return ok;
}

std::string whyUnwritable(const std::string& path) {
  size_t slash = path.find_last_of('/');
  std::string folder = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  if (access(folder.c_str(), W_OK | X_OK) != 0)
    return path + ": cannot write (" + std::strerror(errno) + ")";
  struct stat info;
  if (stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode))
    return path + ": cannot write (" + std::strerror(EISDIR) + ")";
  return "";
}

} // namespace app
