// libFuzzer target: arbitrary bytes as a TressFX .tfx file (see tests/fuzz/CMakeLists.txt).
#include "fuzz_checks.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hair::StrandFile file;
  std::string error;
  if (hair::parseTfx(data, size, "fuzz.tfx", file, error))
    fuzz::checkStrands(file);
  else
    fuzz::checkError(error, "fuzz.tfx");
  return 0;
}
