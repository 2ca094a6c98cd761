// libFuzzer target: the readers of the job files' records
// (engine/io/job_records.h), behind the checksum that a damaged file fails
// first. The first byte picks the record (0 regions, 1 proxy, 2 scale,
// 3 topology, 4 failure); the rest is its bytes. The documented error
// (InvalidInput: a length past the end, an id outside its record, a surface
// that is not manifold) is expected; anything else is a finding. Seeds
// (tests/fuzz/corpus/job_records): records of a two-triangle surface with
// one region, the built-in spike prepared for cutting, and one scale,
// written by the writers of these readers.
#include "engine/core/errors.h"
#include "engine/io/job_records.h"

#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  scales::ByteReader reader(bytes, "fuzz");
  try {
    switch (data[0] % 5) {
      case 0: scales::read_regions(reader); break;
      case 1: scales::read_proxy(reader); break;
      case 2: scales::read_patch(reader); break;
      case 3: scales::read_topology(reader); break;
      default: scales::read_failure(reader); break;
    }
  } catch (const scales::Error&) {
  }
  return 0;
}
