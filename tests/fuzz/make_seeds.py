#!/usr/bin/env python3
"""Writes the mesh seed corpora of the fuzz targets (tests/fuzz/corpus/mesh_*):
small files copied from the fixtures of tests/test_mesh_io.cpp (the
octahedron, PLY attributes, OBJ groups, STL ASCII and binary, and some of the
defect cases). Run from the repository root when the fixtures change; the
output is committed. The config and expression corpora are written by hand
(tests/fuzz/corpus/config, tests/fuzz/corpus/expression); .ci/fuzz adds
configs/*.yaml to the config corpus at run time."""
import os
import struct

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")


def write(folder, name, data):
    path = os.path.join(ROOT, folder)
    os.makedirs(path, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(path, name), "wb") as f:
        f.write(data)


# Octahedron (test_mesh_io.cpp make_octahedron), in every format.
a, b, c = repr(1.0 / 3.0), repr(2.0 ** 0.5), "1e-300"
octa_v = [(a, c, "0"), ("-" + a, "0", "-" + c), ("0", b, "0.1"), ("0", "-" + b, "0"), ("0", "0", "7e22"),
          (c, "0", "-3.141592653589793")]
octa_f = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
write("mesh_obj", "octahedron.obj",
      "".join("v %s %s %s\n" % v for v in octa_v) + "".join("f %d %d %d\n" % (i + 1, j + 1, k + 1) for i, j, k in octa_f))
write("mesh_off", "octahedron.off",
      "OFF\n6 8 0\n" + "".join("%s %s %s\n" % v for v in octa_v) + "".join("3 %d %d %d\n" % f for f in octa_f))

# OBJ: groups, texture/normal indices, negative indices, colours, polylines, defects.
write("mesh_obj", "groups.obj",
      "# a strip: a quad, a triangle, a pentagon\n"
      "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\nv 3 1 0\nv 3 2 0\n"
      "vt 0 0\nvn 0 0 1\ng left\nf 1/1/1 2/1/1 6/1/1 5/1/1\ng middle shared\nf 2//1 3//1 7//1\nf 2 7 6\n"
      "o right_object\ng shared\nf -7 -6 -2 -1 -3\n")
write("mesh_obj", "rgb.obj", "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 0.5\nf 1 2 3\n")
write("mesh_obj", "spare.obj", "v 9 9 9\nv 0 0 0\nv 8 8 8\nv 1 0 0\nv 0 1 0\nv 7 7 7\nf 2 4 5\n")
write("mesh_obj", "polyline.obj", "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 0 1 0\nf 1 2 4\nl 1 2 3\nl 3 4\n")
write("mesh_obj", "bowtie.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv -1 0 0\nv -1 -1 0\nf 1 2 3\nf 1 4 5\n")
write("mesh_obj", "nonmanifold.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n")
write("mesh_obj", "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 9\n")

# OFF: a tetrahedron pair sharing a vertex, a polygon, defects.
write("mesh_off", "tets.off", "OFF\n7 8 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n-1 0 0\n0 -1 0\n0 0 -1\n"
      "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n3 0 4 5\n3 0 6 4\n3 0 5 6\n3 4 6 5\n")
write("mesh_off", "quad.off", "OFF\n# a comment\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")
write("mesh_off", "corners.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n")

# PLY ASCII with colours and extra vertex/face properties.
ply_tail = "element face 2\nproperty list uchar int vertex_indices\nproperty float quality\nend_header\n"
write("mesh_ply", "colour_ascii.ply",
      "ply\nformat ascii 1.0\ncomment a quad and a triangle\nelement vertex 6\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property float mask\nproperty int label\n" + ply_tail +
      "0 0 0 255 0 0 0.5 10\n1 0 0 0 255 0 1.5 11\n1 1 0 0 0 255 2.5 12\n0 1 0 1 2 3 3.5 13\n"
      "9 9 9 4 5 6 4.5 14\n0 2 0 7 8 9 5.5 15\n4 0 1 2 3 0.25\n3 3 2 5 0.75\n")


def binary_ply(big):
    e = ">" if big else "<"
    out = ("ply\nformat %s 1.0\nelement vertex 5\n"
           "property double x\nproperty double y\nproperty double z\n"
           "property float red\nproperty float green\nproperty float blue\nproperty float mask\n"
           "property list uchar float normals_unused\n"
           "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
           "element face 2\nproperty list int uint vertex_index\nproperty float quality\nend_header\n"
           % ("binary_big_endian" if big else "binary_little_endian")).encode()
    xyz = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0.1, 0.2, 1.0 / 3.0)]
    rgb = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (0.5, 0.5, 0.5), (0.2, 0.4, 0.6)]
    for i in range(5):
        out += struct.pack(e + "3d", *xyz[i]) + struct.pack(e + "3f", *rgb[i]) + struct.pack(e + "f", 0.25 * i)
        out += struct.pack(e + "Bff", 2, 1, 2)
    out += struct.pack(e + "ii", 0, 1)
    out += struct.pack(e + "i4If", 4, 0, 1, 2, 3, 1.5) + struct.pack(e + "i3If", 3, 3, 2, 4, 2.5)
    return out


write("mesh_ply", "binary_le.ply", binary_ply(False))
write("mesh_ply", "binary_be.ply", binary_ply(True))
# The pipeline's own output layout: face scale_id / proxy_id, per-face texcoords.
out = ("ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
       "property float z\nelement face 2\nproperty list uchar int vertex_indices\nproperty int scale_id\n"
       "property uchar proxy_id\nproperty list uchar float texcoord\nend_header\n").encode()
for p in [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]:
    out += struct.pack("<3f", *p)
out += struct.pack("<B3iiB", 3, 0, 1, 2, 7, 1) + struct.pack("<B6f", 6, 0, 0, 1, 0, 0, 1)
out += struct.pack("<B3iiB", 3, 0, 3, 1, -1, 0) + struct.pack("<B", 0)
write("mesh_ply", "attributes_le.ply", out)
write("mesh_ply", "points_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 0 0\n")

# STL: the tetrahedron, ASCII and binary (whose header starts with "solid").
tet = [(0, 0, 0, 0, 1, 0, 1, 0, 0), (0, 0, 0, 1, 0, 0, 0, 0, 1), (0, 0, 0, 0, 0, 1, 0, 1, 0), (1, 0, 0, 0, 1, 0, 0, 0, 1)]
normals = ["0 0 -1", "0 -1 0", "-1 0 0", "1 1 1"]
ascii_stl = "solid tet\n"
for n, f in zip(normals, tet):
    ascii_stl += "facet normal %s\n outer loop\n" % n
    for k in range(3):
        ascii_stl += "  vertex %g %g %g\n" % f[3 * k:3 * k + 3]
    ascii_stl += " endloop\nendfacet\n"
ascii_stl += "endsolid tet\n"
write("mesh_stl", "tet_ascii.stl", ascii_stl)
binary = b"solid this binary header starts with solid on purpose".ljust(80, b" ") + struct.pack("<I", len(tet))
for f in tet:
    binary += struct.pack("<3f", 0, 0, 0) + struct.pack("<9f", *f) + struct.pack("<H", 0)
write("mesh_stl", "tet_binary.stl", binary)
write("mesh_stl", "tet_truncated.stl", binary[:-30])
