// The machine a run was on, for the reports. On a CPU device such as lavapipe the CPU is the
// device, and its speed decides every timing; on any device the CPU baseline runs on it.
#pragma once
#include "vk/context.h"

#include <nlohmann/json.hpp>

#include <string>

namespace app {

// The CPU's name from the text of /proc/cpuinfo: its first "model name", with the family and model
// numbers where the text gives them (x86), which tell apart the generations that a virtual
// machine's bare name ("AMD EPYC") hides; "unknown" where it names no model.
std::string cpuNameFromCpuinfo(const std::string& cpuinfo);

struct Host {
  std::string cpu;      // cpuNameFromCpuinfo of this machine's /proc/cpuinfo
  unsigned logicalCpus; // the threads the hardware runs at once (std::thread::hardware_concurrency)
};

Host thisHost();

// {"cpu": …, "logical_cpus": …}: the reports' "host".
nlohmann::json hostJson(const Host& host);

// "AMD EPYC (family 23, model 1), 2 logical CPUs"
std::string hostLine(const Host& host);

// "llvmpipe (LLVM 15.0.6, 256 bits) (llvmpipe Mesa 22.3.6 (LLVM 15.0.6))": the device and its driver.
std::string deviceLine(const std::string& device, const std::string& driver);

// Prints the device and the host, as every command that times or renders starts.
void printDeviceAndHost(const vk::Context& context);

} // namespace app
