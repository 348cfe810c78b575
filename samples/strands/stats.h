// Order statistics of timing samples, and atomic file writes for the outputs.
#pragma once
#include <string>
#include <vector>

namespace app {

// The q-quantile (0..1) by linear interpolation between order statistics; NaN when empty.
double quantile(std::vector<double> samples, double q);
inline double median(const std::vector<double>& samples) { return quantile(samples, 0.5); }

// Writes `content` to `path` through a temporary file renamed into place: never half-written. A
// symbolic link is written through (vk::writeTarget).
bool writeFileAtomic(const std::string& path, const std::string& content, std::string& error);

// Why `path` could not be written ("" when it could: its temporary file could be made beside it,
// and it is a regular file or nothing yet), in writeFileAtomic's words, so a run can refuse before
// it starts.
std::string whyUnwritable(const std::string& path);

} // namespace app
