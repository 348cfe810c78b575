// The host's CPU, read from /proc/cpuinfo.
#include "host.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

namespace app {

namespace {

// `text` less the spaces and tabs at its ends.
std::string trimmed(const std::string& text) {
  size_t begin = text.find_first_not_of(" \t\r"), end = text.find_last_not_of(" \t\r");
  return begin == std::string::npos ? "" : text.substr(begin, end + 1 - begin);
}

// The value of the first "key : value" line whose key is `key` ("" when there is none).
std::string field(const std::string& text, const std::string& key) {
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);)
    if (size_t colon = line.find(':'); colon != std::string::npos && trimmed(line.substr(0, colon)) == key)
      return trimmed(line.substr(colon + 1));
  return "";
}

} // namespace

std::string cpuNameFromCpuinfo(const std::string& cpuinfo) {
  std::string name = field(cpuinfo, "model name");
  if (name.empty()) return "unknown";
  std::string family = field(cpuinfo, "cpu family"), model = field(cpuinfo, "model");
  if (!family.empty() && !model.empty()) name += " (family " + family + ", model " + model + ")";
  return name;
}

Host thisHost() {
  std::ifstream file("/proc/cpuinfo");
  std::stringstream text;
  text << file.rdbuf();
  return {cpuNameFromCpuinfo(text.str()), std::max(1u, std::thread::hardware_concurrency())};
}

nlohmann::json hostJson(const Host& host) {
  return {{"cpu", host.cpu}, {"logical_cpus", host.logicalCpus}};
}

std::string hostLine(const Host& host) {
  return host.cpu + ", " + std::to_string(host.logicalCpus) + " logical CPU" + (host.logicalCpus == 1 ? "" : "s");
}

std::string deviceLine(const std::string& device, const std::string& driver) {
  return device + " (" + driver + ")";
}

void printDeviceAndHost(const vk::Context& context) {
  std::printf("device: %s\nhost: %s\n", deviceLine(context.deviceName, context.driverName).c_str(),
              hostLine(thisHost()).c_str());
}

} // namespace app
