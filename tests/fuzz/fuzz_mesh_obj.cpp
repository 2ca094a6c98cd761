// libFuzzer target: the OBJ reader, both entry points (read_mesh, and
// read_obj_polylines for the lateral line's `l` elements) on a .obj file.
#include "tests/fuzz/fuzz_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  scales::fuzz::read_as(".obj", data, size);
  static scales::fuzz::InputFile file(".obj");
  const std::filesystem::path& path = file.write(data, size);
  try {
    const auto polylines = scales::read_obj_polylines(path);
    (void)polylines;
  } catch (const scales::Error&) {
  }
  return 0;
}
