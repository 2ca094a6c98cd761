// libFuzzer target: the OFF (read_mesh on a .off file).
#include "tests/fuzz/fuzz_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  scales::fuzz::read_as(".off", data, size);
  return 0;
}
