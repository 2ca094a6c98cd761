#pragma once
//! The engine's types as binary records (engine/io/binary_io.h), for the job
//! files of a sharded run (graph/checkpoint.h). Each `read_*` checks what it
//! reads: lengths against the file, ids against the record (a region's faces
//! and boundary against its surface, a scale's triangles against its points),
//! and throws InvalidInput naming the file where they do not hold.

#include "engine/core/scale_types.h"
#include "engine/core/squamation.h"
#include "engine/io/binary_io.h"
#include "engine/mesh/topology.h"

namespace scales {

void write(ByteWriter& w, const Frame& frame);
Frame read_frame(ByteReader& r);

void write(ByteWriter& w, const Site& site);
Site read_site(ByteReader& r);

void write(ByteWriter& w, const Topology& topology);
Topology read_topology(ByteReader& r);

void write(ByteWriter& w, const PreparedProxy& proxy);
PreparedProxy read_proxy(ByteReader& r);

//! The refined surface as points and faces (rebuilt with fill_trimesh: the
//! same vertex and face ids), its face regions, UVs and the region list.
void write(ByteWriter& w, const Regions& regions);
Regions read_regions(ByteReader& r);

//! A scale; its global ids are checked by the reader of the part, which knows
//! the surface (graph/checkpoint.h).
void write(ByteWriter& w, const ScalePatch& patch);
ScalePatch read_patch(ByteReader& r);

void write(ByteWriter& w, const RegionFailure& failure);
RegionFailure read_failure(ByteReader& r);

}  // namespace scales
