#pragma once
//! The run configuration: one plain struct per section of the YAML schema
//! documented in configs/README.md. `load_config` parses and validates a file;
//! every error names the key path and the YAML line and column.

#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace scales {

using Vec3 = std::array<double, 3>;

//! The input surface: a mesh file or a built-in shape (`builtin:NAME`).
struct MeshSpec {
  std::string source;                     //!< as written in the config
  std::filesystem::path path;             //!< resolved against the config's folder; empty for built-ins
  std::string builtin;                    //!< built-in shape name; empty for files
  std::map<std::string, double> params;   //!< built-in shape parameters
  bool is_builtin() const { return !builtin.empty(); }
};

//! Where scales grow (paper Fig. 2, left). Default: the whole mesh.
struct GrowthRegionSpec {
  enum class Kind { all, vertex_color, vertex_mask, face_list, obj_group, box, sphere, half_space };
  Kind kind = Kind::all;
  std::filesystem::path file;             //!< PLY with colours/mask, face list, or OBJ with groups;
                                          //!< empty = the input mesh file itself
  std::array<int, 3> color{0, 0, 255};    //!< vertex_color: the painted colour
  double color_tolerance = 0.1;           //!< vertex_color: max distance in [0,1] RGB
  std::string property = "mask";          //!< vertex_mask: PLY vertex property name
  double threshold = 0.5;                 //!< vertex_mask: vertices with value >= threshold are in
  std::vector<std::string> groups;        //!< obj_group: OBJ group names
  Vec3 min{0, 0, 0}, max{0, 0, 0};        //!< box
  Vec3 center{0, 0, 0};                   //!< sphere
  double radius = 0;                      //!< sphere
  Vec3 point{0, 0, 0}, normal{0, 0, 1};   //!< half_space: keeps the side `normal` points to
  bool invert = false;                    //!< take the complement
};

//! A pinhole camera for the paper's screen-space stroke (3.1).
struct CameraSpec {
  Vec3 eye{0, 0, 5}, target{0, 0, 0}, up{0, 1, 0};
  double fov_y_deg = 45;
  int width = 1920, height = 1080;
};

//! The lateral line (3.1): a model-space polyline, an OBJ `l` file, or a
//! screen-space stroke through a camera. Several may be given (section 6).
struct LateralLineSpec {
  enum class Kind { polyline, obj_file, stroke };
  Kind kind = Kind::polyline;
  std::vector<Vec3> points;                      //!< polyline, model space
  std::filesystem::path file;                    //!< obj_file
  std::vector<std::array<double, 2>> stroke;     //!< stroke, pixels (origin top-left)
  CameraSpec camera;                             //!< stroke
};

//! A proxy model (4): a built-in name (`builtin:plate`) or a mesh file.
struct ProxySpec {
  std::string source = "builtin:plate";
  std::filesystem::path path;   //!< resolved; empty for built-ins
  std::string builtin = "plate";
  std::map<std::string, double> params;  //!< a built-in's parameters ({builtin, params}); checked
  //! {..., reach_above: H}: the raised part above H may reach past the cell
  //! (Proxy::reach_above); unset: the proxy's own (+inf but for the shingles).
  std::optional<double> reach_above;
  bool is_builtin() const { return !builtin.empty(); }
};

//! One proxy of a mix.
struct ProxyChoice {
  ProxySpec proxy;
  double weight = 1;   //!< weighted mix: the proxy's relative share of the regions (> 0)
  //! by_attribute: the proxy is taken where the attribute is below this (and
  //! not below the previous entry's bound); the last entry has none (+inf).
  double below = std::numeric_limits<double>::infinity();
};

//! What a role (the lateral line's sites, or the others) places: one proxy,
//! a mix chosen per region from the seed (`[{proxy: P, weight: W}, ...]`),
//! or a mix chosen by a vertex attribute of the input mesh
//! (`{by_attribute: NAME, proxies: [{proxy: P, below: T}, ..., {proxy: Q}]}`).
struct ProxyMix {
  enum class Kind { single, weighted, by_attribute };
  Kind kind = Kind::single;
  std::vector<ProxyChoice> choices{ProxyChoice{}};  //!< never empty; single: one entry
  std::string attribute;                            //!< by_attribute: the PLY vertex property
  const ProxySpec& first() const { return choices.front().proxy; }
};

//! Seeded per-scale variation (`proxies.variation`): each scale draws its
//! values from the run's seed and its region id alone
//! (engine/core/scale_random.h), so the result is the same for any thread
//! or shard count. All 0 (the default) leaves every scale as the fit makes it.
struct VariationSpec {
  double height = 0;        //!< height times a factor uniform in [1 - height, 1 + height]; in [0, 1)
  double size = 0;          //!< footprint times a factor uniform in [1 - size, 1]; in [0, 0.9]
  double rotation_deg = 0;  //!< turned about the normal by an angle uniform in [-r, r]; in [0, 180]
  double tilt_deg = 0;      //!< leaned towards o_x by an angle uniform in [-t, t]; in [0, 60]
  bool active() const { return height > 0 || size > 0 || rotation_deg > 0 || tilt_deg > 0; }
};

struct ProxiesSpec {
  ProxyMix lateral;             //!< on the lateral line's sites
  ProxyMix other;               //!< everywhere else
  VariationSpec variation;      //!< seeded jitter of every scale
  double safety_height = 0.05;  //!< faces with a vertex above this z are unsafe to cut (4.1)
  int fit_iterations = 20;      //!< scale-and-move rounds of the fit (4.1)
  double stitch_shrink = 0.97;  //!< the stitch ring is (1 - this) x the region radius wide, where there is room
  //! Degrees every proxy turns about its z axis (counter-clockwise seen from
  //! +z) before it is placed: 0 puts the proxy's +x along o_x and +y along
  //! o_y (across the lateral line), 90 its +y along o_x.
  double rotate_deg = 0;
};

struct FieldSpec {
  int site_iterations = 500;     //!< first level: on the Delaunay graph of the sites
  int surface_iterations = 500;  //!< second level: on the surface triangulation
  double tolerance = 1e-6;       //!< max change of a direction per step
};

//! The sizing field of paper section 6 (`scales.sizing`): a factor f(p) > 0
//! of the local scale spacing gamma * f(p), which grades the spawning and
//! weights the CVT so that scales change size over the surface.
struct SizingSpec {
  enum class Kind { none, vertex_attribute, lateral_distance, expression };
  Kind kind = Kind::none;
  std::filesystem::path file;       //!< vertex_attribute: a PLY; empty = the mesh file itself
  std::string property = "size";    //!< vertex_attribute: the PLY vertex property
  double from = 1, to = 1;          //!< lateral_distance: the factor at the line's start and end
  std::string expression;           //!< expression: in x, y, z, t (engine/config/expression.h)
  double min = 0.1, max = 10;       //!< the factor is clamped to [min, max]
  bool active() const { return kind != Kind::none; }
};

struct CvtSpec {
  int iterations = 30;
  double tolerance = 1e-4;       //!< relative energy change that stops Lloyd
  double edge_length = 0.25;     //!< surface refinement target, as a fraction of gamma
};

struct OutputSpec {
  std::filesystem::path path = "scales.ply";  //!< resolved against the config's folder (.ply .obj .off .glb .gltf)
  int subdivision_levels = 0;                 //!< Loop subdivision of the result (paper Fig. 1)
  //! The instancing point set (`output.instances`, or --instances): one PLY
  //! vertex per placed scale; empty = not written.
  std::filesystem::path instances;
  enum class GltfSplit { none, proxy };
  GltfSplit gltf_split = GltfSplit::none;     //!< glTF: one primitive, or one per proxy id
  double crease_angle_deg = 60;               //!< glTF normals split above this dihedral angle
  //! Vertex coordinates of PLY, OBJ and OFF output: doubles (exact), or
  //! 32-bit floats, what renderers and glTF take (`output.precision`).
  enum class Precision { double_, single };
  Precision precision = Precision::double_;
};

//! Resolution of intersections between scales (paper section 5's limit,
//! graph/resolve_intersections.h): rounds that lower every scale in an
//! intersecting pair and synthesise it again.
struct ResolveSpec {
  bool enabled = true;
  int max_rounds = 8;          //!< lowering rounds; scales still intersecting then keep their surface patch
  double height_factor = 0.75; //!< a lowered scale's height is multiplied by this each round
  //! Largest factor on the height of an imbricate scale's overhang (what lies
  //! above its proxy's reach_above), raised by lift_factor a round before
  //! any lowering; 1: no lifting.
  double max_lift = 3.0;
  //! The overhang lift's growth per round: 1.75 reaches max_lift = 3 in two
  //! rounds (each round synthesises and detects every scale it lifts).
  double lift_factor = 1.75;
  //! Rounds after the lowering that synthesise the scales still in a pair at
  //! full height with a footprint 0.75 times the last round's (0.75, 0.56,
  //! 0.42, 0.32 of the cell's fit), each kept where that clears it; 0: none.
  int shrink_rounds = 4;
};

//! What the run's validation checks (the report's validation section).
struct ValidationSpec {
  //! neighbours: the per-scale detection's count after resolution (each scale
  //! against itself, the scales near it and the kept surface); full: CGAL's
  //! self_intersections on the whole assembled mesh; off: not checked (-1).
  enum class SelfIntersections { neighbours, full, off };
  SelfIntersections self_intersections = SelfIntersections::neighbours;
};

//! What the load does with an input mesh it cannot use as it is (`repair`).
struct RepairSpec {
  //! error: a degenerate face (zero area, a repeated vertex) is an error
  //! naming it (exit 65); remove: it is removed with a warning (which opens
  //! a hole where it sat inside a closed surface).
  enum class DegenerateFaces { error, remove };
  //! A closed mesh whose normals point inwards (negative signed volume):
  //! flip: every face is turned around, with a warning; error: exit 65.
  enum class InsideOut { flip, error };
  DegenerateFaces degenerate_faces = DegenerateFaces::error;
  InsideOut inside_out = InsideOut::flip;
};

//! Resource limits of a run (`limits:`): checked against the resource
//! estimate (stages/barrier/resource_estimate.h) before the heavy stages.
struct LimitsSpec {
  //! The most memory, in bytes, the run's estimated peak may reach; 0 = the
  //! default, 75 % of the machine's memory (the least of /proc/meminfo's
  //! MemTotal and the cgroup's memory limit).
  std::uint64_t max_memory = 0;
};

struct Config {
  std::filesystem::path file;         //!< the config file itself (empty when built in code)
  MeshSpec mesh;
  GrowthRegionSpec growth_region;
  std::vector<LateralLineSpec> lateral_lines;
  double gamma = 0.1;                 //!< scale spacing, model units (3.1)
  double alpha = 0.0;                 //!< anisotropy, model units (3.3)
  SizingSpec sizing;                  //!< scale size over the surface (section 6)
  ProxiesSpec proxies;
  FieldSpec field;
  CvtSpec cvt;
  OutputSpec output;
  ResolveSpec resolve;
  ValidationSpec validation;
  RepairSpec repair;
  LimitsSpec limits;
  double max_failed_fraction = 0.05;  //!< the run fails when more regions fail than this
  int threads = 0;                    //!< 0 = all cores
  std::uint64_t seed = 1;
};

//! Parses and validates a YAML config. `overrides` are `key.sub=value` strings
//! (the command line's --set), applied before validation.
//! \throw MissingFile when the config or a file it names does not exist.
//! \throw ConfigError naming the key path and line:column of what is wrong:
//! every independent error of the config, one per line in the file's order
//! (a YAML syntax error, or a --set that cannot apply, alone).
Config load_config(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

//! Parses a config from a string; relative paths resolve against `base_dir`.
//! Without `check_inputs` the files it names need not exist (a checkpoint's
//! config, whose inputs the checkpoint holds: graph/checkpoint.h).
Config parse_config(const std::string& yaml_text, const std::filesystem::path& base_dir,
                    const std::vector<std::string>& overrides = {},
                    const std::string& display_name = "<config>", bool check_inputs = true);

}  // namespace scales
