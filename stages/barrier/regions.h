#pragma once
//! The regions of the squamation, as section 4 receives them: the subdivided
//! surface of the restricted Voronoi diagram, each face's region, and per
//! region its site, faces and boundary loop (its proxy is chosen after, by
//! stages/barrier/proxy_choice.h). Every region is made a
//! topological disk (one edge-connected piece, V - E + F = 1, one simple
//! boundary loop) before it is handed on.
//!
//! Repair. A region that is not a disk (two pieces, an annulus around a handle
//! or a hole, a loop pinched at a vertex, a handle inside) keeps the largest
//! disk that grows from its site's face by adding faces that keep it a disk
//! (a face joins along one edge with a new vertex, or along two edges); the
//! faces left over go, piece by piece, to the neighbouring region that shares
//! the longest boundary with the piece, preferring one that touches it along a
//! single run of edges (so that a strip cut from an annulus does not go back
//! to it). This is repeated until every region is a disk (a neighbour that
//! received faces is checked again).

#include "engine/core/squamation.h"

#include <vector>

namespace scales {

struct RegionsResult {
  Regions regions;
  int split_components = 0;   //!< regions found in more than one piece
  int annuli = 0;             //!< regions with a number of boundary loops other than one
  int pinched = 0;            //!< regions whose boundary visits a vertex twice
  int bad_euler = 0;          //!< regions with one simple loop but V - E + F != 1 (a handle inside)
  int faces_reassigned = 0;   //!< faces handed to a neighbouring region by the repairs
  int orphaned_faces = 0;     //!< leftover faces with no neighbouring region (set to -1)
  int empty_dropped = 0;      //!< sites without faces, dropped
  int repair_rounds = 0;      //!< rounds of check-and-repair until every region was a disk
};

//! Builds the regions from the subdivided surface. Region ids are dense,
//! 0..N-1 in site order over the sites that keep faces. Each boundary is one closed loop of vertex ids of
//! `rvd.mesh`, with the region on the left of each step (counter-clockwise
//! seen from outside), starting at its smallest vertex id.
//! \pre rvd.face_region has one entry per face, each -1 or a site id.
//! \throw InvalidInput when sizes or ids disagree; InternalError when a region
//! cannot be made a disk.
//! The result's surface is a copy of rvd.mesh: OpenMesh meshes have no move
//! operations (their virtual destructors suppress them), so std::move of one
//! copies it too.
RegionsResult extract_regions(const RestrictedVoronoi& rvd, const std::vector<Site>& sites);

}  // namespace scales
