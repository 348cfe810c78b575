// Quantiles and atomic writes.
#include "stats.h"

#include "hair/strand_files.h"
#include "vk/image_file.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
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
  std::string target = vk::writeTarget(path);
  std::string temporary = vk::temporaryFor(target);
  std::FILE* file = std::fopen(temporary.c_str(), "wb");
  bool ok = file && std::fwrite(content.data(), 1, content.size(), file) == content.size();
  if (file) ok = std::fclose(file) == 0 && ok;
  if (ok) ok = std::rename(temporary.c_str(), target.c_str()) == 0;
  if (!ok) {
    error = path + ": cannot write (" + std::strerror(errno) + ")";
    std::remove(temporary.c_str());
  }
  return ok;
}

std::string whyUnwritable(const std::string& path) {
  std::string target = vk::writeTarget(path);
  // The rename would replace whatever is there: a device, a FIFO or a socket (as root, /dev/null
  // itself) must be refused, not swapped for a regular file.
  std::error_code ignored; // a path that is not there yet is written
  std::filesystem::file_type type = std::filesystem::status(target, ignored).type();
  if (type == std::filesystem::file_type::directory) return path + ": cannot write (" + std::strerror(EISDIR) + ")";
  if (const char* kind = hair::specialFileKind(type))
    return path + ": not a regular file (" + kind + "), so it is not replaced";
  // The write's own temporary file, made and removed: access(W_OK) goes by the permission bits,
  // which root passes, so it allowed folders such as /sys and /proc that take no new file, and the
  // write failed after the frames.
  std::string probe = vk::temporaryFor(target);
  int file = open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0666);
  if (file < 0) return path + ": cannot write (" + std::strerror(errno) + ")";
  close(file);
  unlink(probe.c_str());
  return "";
}

} // namespace app
