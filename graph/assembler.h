#pragma once
//! The concurrent mesh assembler. Regions are added as they finish, from any
//! thread, each into its own slot (no lock on the hot path). `weld` then
//! welds the scales to each other and to the surface kept outside the growth
//! region by global vertex id (never by position) into flat arrays and
//! orders the result by region id, so the output bytes do not depend on the
//! thread count.

#include "engine/core/mesh.h"
#include "engine/core/scale_types.h"
#include "engine/core/squamation.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/mesh_arrays.h"

#include <atomic>
#include <optional>
#include <vector>

namespace scales {

//! What the assembly counts, beside the mesh.
struct AssemblyFigures {
  int scales_placed = 0;
  int scales_failed = 0;         //!< regions that fell back to their surface patch
  int genus_added = 0;           //!< sum of the placed scales' genera
};

//! The welded output as flat arrays: what the run validates and writes.
struct WeldedMesh : AssemblyFigures {
  MeshArrays mesh;
  //! Per face: scale id (-1 = kept surface), proxy id (kSurfaceProxyId on
  //! the kept surface), scale_rand, UVs where the proxy has them; per
  //! vertex: the normalised height (0 on the weld and the kept surface).
  FaceAttributes attributes;
};

//! The welded output as a TriMesh (the same vertices and faces in the same
//! order), for what needs its connectivity.
struct AssembledMesh : AssemblyFigures {
  TriMesh mesh;
  FaceAttributes attributes;     //!< as WeldedMesh's
};

class MeshAssembler {
public:
  //! \pre `regions` outlives the assembler. `seed`: the run's (config.seed),
  //! from which each scale's scale_rand is drawn.
  explicit MeshAssembler(const Regions& regions, std::uint64_t seed = 1);

  //! Stores a region's scale. Thread-safe for distinct region ids.
  void add(ScalePatch patch);
  //! Marks a region as failed: it keeps its surface patch. Thread-safe.
  void add_failure(RegionFailure failure);

  int finished() const { return finished_.load(std::memory_order_relaxed); }

  //! Welds everything into flat arrays, ordered by region id.
  //! \pre every region was added or failed.
  WeldedMesh weld() const;
  //! weld() as a TriMesh. \throw InternalError naming the first face that
  //! does not fit an oriented 2-manifold (a pinched vertex whose fans are
  //! open is represented, and validate_mesh reports it).
  AssembledMesh assemble() const;
  //! Frees the scales once welded, for the stages after the assembly: the
  //! regions then read as bare to patch() (the failures stay).
  void release_scales();

  //! The failures, ordered by region id.
  std::vector<RegionFailure> failures() const;

  //! Region `region`'s scale, or nullptr when it keeps its surface patch.
  const ScalePatch* patch(int region) const;
  //! Replaces a placed scale by another of the same region with the same
  //! weld ids (its boundary) in the same order: the resolution of
  //! intersections lowers scales (new positions) and shrinks them (a new
  //! cut) this way. Thread-safe for distinct region ids.
  //! \throw InternalError when the region has no scale or the boundary differs.
  void replace(ScalePatch patch);
  //! Takes a placed scale back: the region keeps its surface patch and is
  //! listed among the failures with `failure`'s stage and reason.
  //! Thread-safe for distinct region ids.
  void fall_back(RegionFailure failure);

private:
  //! Per vertex of the refined surface, its output number when the output
  //! uses it (a vertex of a kept surface face or of a scale's boundary,
  //! welded by id), in surface id order; -1 otherwise. `count`: how many.
  std::vector<int> number_shared_vertices(int& count) const;

  const Regions& regions_;
  std::uint64_t seed_;
  std::vector<std::optional<ScalePatch>> patches_;
  std::vector<std::optional<RegionFailure>> failures_;
  std::atomic<int> finished_{0};
};

}  // namespace scales
