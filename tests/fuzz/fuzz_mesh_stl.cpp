// libFuzzer target: the STL, ASCII and binary: the reader tells them apart (read_mesh on a .stl file).
#include "tests/fuzz/fuzz_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  scales::fuzz::read_as(".stl", data, size);
  return 0;
}
