// libFuzzer target: the PLY, ASCII and binary (both endiannesses): the header decides (read_mesh on a .ply file).
#include "tests/fuzz/fuzz_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  scales::fuzz::read_as(".ply", data, size);
  return 0;
}
