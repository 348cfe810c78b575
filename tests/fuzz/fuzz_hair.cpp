// libFuzzer target: arbitrary bytes as a Cem Yuksel .hair file (see tests/fuzz/CMakeLists.txt).
#include "fuzz_checks.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hair::StrandFile file;
  std::string error;
  if (hair::parseHair(data, size, "fuzz.hair", file, error)) {
    fuzz::checkStrands(file);
    fuzz::require(file.inverseMasses.empty()); // .hair stores no masses
  } else {
    fuzz::checkError(error, "fuzz.hair");
  }
  return 0;
}
