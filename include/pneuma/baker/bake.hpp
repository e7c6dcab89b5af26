// Baking a breathing model onto one game character (`pneuma-bake bake`, docs/characters.md):
// exact path for characters with the template's topology (Poisson solves of G_m on the
// character's own triangles), transfer for any other mesh (skeleton or shape alignment, a
// non-rigid fit of the whole template onto the character, Poisson solves of G_m on the fitted
// template, closest-point transfer with barycentric interpolation), then measurement and
// calibration of volume and chest share on the character's own surface (welded, openings
// capped, clothes left out), pose mapping, write_baked (sparsify, quantize, level-of-detail
// order) and, optionally, glTF with morph targets. The stages live in baker/bake/.
//
// The bake reads the model through BreathingModelView, a narrow plain-data interface, so it does
// not depend on how the model was learned or stored (.pnml): an adapter fills it from a learned
// model (template mesh, its per-vertex fields U_m from BreathSCAPE's Poisson solve of G_m,
// optionally the G_m themselves, the weight table and the breathing pose regression).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pneuma/baker/baked_writer.hpp"
#include "pneuma/baker/character.hpp"
#include "pneuma/baker/gltf_export.hpp"
#include "pneuma/baker/render.hpp"
#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

// Torso region labels per template triangle (same values as the .pnml format's PN_REGION_*).
constexpr uint8_t kRegionNone = 0, kRegionChest = 1, kRegionStomach = 2;

struct BreathingModelView {
    std::string name = "model";  // for errors and the report (usually the .pnml path)
    // Template mesh: closed, metres, Y up, +Z forward, feet at y ~ 0, in rest pose.
    std::vector<float> vertices;      // V x 3
    std::vector<uint32_t> triangles;  // T x 3, counter-clockwise seen from outside
    std::vector<uint8_t> part;        // per triangle: index into part_names
    std::vector<uint8_t> region;      // per triangle: kRegion*
    std::vector<std::string> part_names;  // classified by name: head, hand, foot, arm, leg, else torso
    std::vector<uint32_t> anchor;     // vertices whose centroid a Poisson solve keeps still (feet); may be empty

    // Breathing components: displacement[m] = U_m on the template (V x 3, metres per unit
    // weight). gradients[m] = G_m (T x 9, row-major 3x3 per triangle), optional: when present the
    // exact path solves them on the character's own triangles.
    uint32_t basis_count = 0;
    std::vector<std::vector<float>> displacement;
    std::vector<std::vector<float>> gradients;

    // w_m(s, v) in the .pnb CUBIC_S_LINEAR_V layout: table[k][m][2] = {intercept, slope}.
    uint32_t s_knots = 0;
    float s_min = 0.f, s_max = 1.f, v_min = -1.f, v_max = 3.f;
    std::vector<float> table;

    // Breathing pose (paper eqs. 9-10), per canonical joint name (joint_map.hpp: "spine",
    // "chest", "neck", "clavicle_l", "shoulder_l", ...): rotation vector = coef[g][0] + v coef[g][1]
    // in the template's world frame. Mapped onto the character's joints by the bake.
    std::vector<RawPoseJoint> pose;
    float rest_volume_l = 0.f;
    std::string provenance;  // copied into the asset metadata
};

// Checks sizes, indices, labels and finite values; errors name the model and the field.
Status validate_model_view(const BreathingModelView& m);

// w_m(s, v) with the runtime's interpolation (uniform Catmull-Rom over s, linear in v, clamped).
void model_view_weights(const BreathingModelView& m, double s, double v, double* out);

enum class BakePath { Auto, Exact, Transfer };
enum class TableChoice { Auto, LinearV, Bicubic };

struct BakeOptions {
    BakePath path = BakePath::Auto;  // Auto: Exact when the character has the template's topology
    std::string joint_map_path;      // user joint mapping (joint_map.hpp); empty: conventions only
    bool use_skeleton = true;        // align and classify by the skin when its joints map
    // Non-rigid fit of the whole template onto the character's surface (closest points of each
    // body class, smooth displacements, stiff to loose): iterations (0 disables).
    uint32_t fit_iterations = 12;
    // Non-rigid fit of the template's limbs (transfer path): each arm (with its hand) and leg
    // (with its foot) is first turned about its root and stretched along its axis so that its
    // root -> tip segment lies on the character's (segment alignment from the shape or skin
    // classes, twice, re-classifying in between), then its arm and leg vertices join the
    // closest-point fit, each against the character's triangles of its own class.
    bool fit_limbs = true;
    // Character vertices within transfer_full_m of the fitted template surface take its deltas
    // fully; the weight falls smoothly to 0 at transfer_zero_m (clothes and loose geometry).
    float transfer_full_m = 0.04f, transfer_zero_m = 0.12f;
    // Laplacian smoothing passes over the transferred deltas on the character (vertices at the
    // same position are welded, so UV seams do not tear); removes steps where body classes meet.
    uint32_t smooth_iterations = 12;
    // Measurement surface of the transfer path: the character's own body (vertices welded,
    // openings capped, separate parts such as clothes left out) when it can be closed, else
    // the fitted (closed) template. false forces the fitted template.
    bool measure_on_closed_character = true;
    // Calibration: volume change = v and chest share = s on the measurement surface.
    bool calibrate = true;
    uint32_t calibration_v_knots = 9;  // v grid over the control range
    // Control range the calibrated asset covers at least (the union with the model's table range).
    float control_s_min = 0.f, control_s_max = 1.f, control_v_min = -1.f, control_v_max = 3.f;
    // The head, hands, feet and legs are held still (Dirichlet) in the Poisson solves of G_m
    // (on the character on the exact path, on the fitted template on the transfer path), so a
    // torso that grows taller or wider neither lifts the head nor stretches the legs; the neck,
    // the arms and the hips between them and the torso absorb the motion smoothly.
    bool hold_extremities = true;
    // CUBIC_S_LINEAR_V makes pn_collapse exact (BICUBIC collapses to a least-squares line in v);
    // Auto switches to BICUBIC when a linear-in-v table cannot hold the calibration within linear_table_tolerance (relative volume error).
    TableChoice table = TableChoice::Auto;
    float linear_table_tolerance = 0.01f;
    // Sparsity and quantization (write_baked): a vertex is dropped when no basis moves it more
    // than sparsity_tolerance_m over the control range; int16 storage is used when its error
    // bound is at most quantization_tolerance_m, float32 otherwise.
    float sparsity_tolerance_m = 1e-5f;
    float quantization_tolerance_m = 2e-5f;
    bool normals = true;  // normal delta bases (finite differences on the character)
    bool pose = true;     // map the breathing pose onto the character's joints when it has a skin
    // Compression (after calibration): the calibrated deltas, sampled over the whole control
    // range with the runtime's weights, become the character's own orthogonal bases ordered by
    // energy (an SVD of the sampled delta fields), and the fewest of them are kept whose largest
    // error, over every vertex and every sample of the range, against the deltas of all the
    // model's components is at most compress_tolerance_m. The weight table is re-expressed in
    // that basis (same table kind), the normal bases follow the same linear map. false writes the
    // model's components as they are (one basis each, ordered by importance).
    bool compress = true;
    float compress_tolerance_m = 5e-5f;
};

// The fidelity numbers of one bake, over a grid of (s, v) on the control range.
struct BakeReport {
    std::string model, character;
    std::string path;          // "exact" or "transfer"
    std::string alignment;     // "skeleton" or "shape"
    std::string joint_convention;
    std::string measurement;   // what the calibration held: "character" (its own closed body) or "fitted template"
    std::string table;         // "cubic_s_linear_v" or "bicubic"
    uint32_t vertex_count = 0, affected_count = 0, basis_count = 0, pose_joints = 0;
    // Compression: the model's component count (the bases before), the largest error of the
    // written bases against the deltas of all the components over the control range (mm; 0
    // when not compressed), the (s, v) samples it was measured on, and the error of the first k
    // principal bases against those deltas, k = 0 .. rank (mm).
    bool compressed = false;
    uint32_t model_basis_count = 0, compression_samples = 0;
    double compression_error_mm = 0, compression_tolerance_mm = 0;
    std::vector<float> compression_error_by_k_mm;
    uint32_t storage = 0;
    float max_quantization_error_m = 0.f;
    std::vector<float> lod_error_mm;        // per written basis (drop error of bases k..M-1)
    double rest_volume_l = 0;               // measurement surface (the character's body, or the proxy)
    double character_rest_volume_l = 0;     // the character's own body, capped
    double torso_rest_volume_l = 0;         // its chest and stomach regions together
    // Measured on the character's own body (its best measurement where it could not be
    // closed) from the written asset, over s in {0, .1, .25, .35, .5, .6, .75, .85, 1} x
    // v in {-1, -.7, -.5, .4, .5, 1, 1.3, 2, 2.6, 3} L inside the asset's range (knots and
    // points between them):
    double max_volume_error = 0;            // max |dV - v| / max(|v|, 0.5 L)
    double max_chest_share_error = 0;       // max |chest share - s|, |v| >= 0.5 L
    double max_extremity_motion_mm = 0;     // hands, feet, head of the character
    // Locality at maximum inhale (v = min(3 L, v_max)): legs below the crotch (p95, chest
    // breathing), the largest motion of the other classes more than 3% of the height from the
    // torso relative to the torso's (chest and stomach breathing), and the |delta|-weighted
    // height of the motion within the labelled torso (0 its bottom, 1 its top).
    double legs_p95_mm = 0, torso_max_mm = 0, outside_torso_ratio = 0;
    double chest_centroid_height = 0, stomach_centroid_height = 0;
    double max_roughness_mm = 0;            // max |d_i - mean of neighbours| at (s, v_max), welded neighbours
    double max_displacement_mm = 0;         // at (s, v_max), over s
    // The proxy's own figures (only when measurement is "fitted template").
    double proxy_volume_error = 0, proxy_chest_share_error = 0;
    // The fit (transfer path): rms distance of the fitted template's torso and limb vertices to
    // the character's surface of their class, of the character's vertices back to the template,
    // and the fitted template's rest volume.
    double fit_rms_mm = 0, limb_fit_rms_mm = 0, fit_reverse_rms_mm = 0, proxy_rest_volume_l = 0;
    // pn_collapse (two morph targets A(s) + v B(s)): the largest |delta(s, v) - A(s) - v B(s)|
    // over s in {0, 0.25, 0.5, 0.75, 1} and 65 v across the table's v range. 0 for a
    // linear-in-v table (exact); for a bicubic table the error of its least-squares line.
    double collapse_error_mm = 0;
    // Heat maps (bake_to_files with a heatmap_prefix): the volume v (L) they show (maximum
    // inhale, the table's v_max) and the top of their common colour scale, the largest
    // displacement in either picture (mm): the legend's highest label.
    double heatmap_v_l = 0, heatmap_max_mm = 0;
    // How much the calibration changed the model's own weights (|v| >= 0.5 L): the range of the
    // volume scale applied to the model's direction dw/dv (1 = the model already gives v), and
    // the largest share of the chest-share correction in the calibrated weights (0..1).
    double calibration_scale_min = 0, calibration_scale_max = 0, calibration_correction = 0;
    double seconds = 0;
    std::vector<std::string> notes;
    std::string json() const;
    std::string text() const;
};

struct BakeResult {
    RawBaked raw;               // what was written
    std::vector<uint8_t> pnb;   // the .pnb image
    std::vector<uint32_t> basis_order;  // written basis i = raw.bases[basis_order[i]] (write_baked's order)
    // Written basis i as a combination of the model's components on this character:
    // basis_i = sum_m basis_from_model[i][m] * component_m; and the weights in the written basis
    // from the model's: w_i = sum_m weights_from_model[i][m] * w_m (the projection; a permutation
    // when not compressed). The asset's delta at model weights w_m is sum_i w_i basis_i.
    std::vector<std::vector<double>> basis_from_model, weights_from_model;
    BakeReport report;
    // Measurement surface used for calibration: rest vertices, triangles (over welded
    // vertices), chest / stomach regions per triangle, the character triangle each came from
    // (-1 on the fitted template) and per-basis deltas.
    std::vector<float> measure_vertices;
    std::vector<uint32_t> measure_triangles;
    std::vector<uint8_t> measure_region;
    std::vector<int32_t> measure_source_triangle;
    std::vector<std::vector<float>> measure_deltas;
    std::vector<uint8_t> vertex_class;  // per character vertex: BodyClass (below)
    // Transfer path: the template's vertices after the alignment and the non-rigid fit (V x 3,
    // in the character's normalised frame); empty on the exact path.
    std::vector<float> fitted_template;
};

// Body classes of template parts and character vertices.
enum class BodyClass : uint8_t { Torso, Head, Arm, Hand, Leg, Foot };
BodyClass body_class_of_part(const std::string& part_name);
const char* body_class_name(BodyClass c);
// The template vertices breathing leaves still (1 = held): the head, the hands and forearms,
// the feet and the legs below the crotch (classes by part name, body_class_of_part; the crotch
// is the lowest vertex of the torso alone). The Poisson solves of the breathing components hold
// them (Dirichlet): the bake's exact path and fitted template, the learned model's template
// fields U_m (learned_view.hpp) and BreathSCAPE's breathing term (breathscape.hpp).
std::vector<uint8_t> held_template_vertices(const std::vector<float>& vertices, const std::vector<uint32_t>& triangles,
                                            const std::vector<uint8_t>& part, const std::vector<std::string>& part_names);

// Bakes `model` onto `character`. Deterministic. Progress goes to `progress`.
Status bake_character(const BreathingModelView& model, const Character& character, const BakeOptions& options,
                      const Progress& progress, BakeResult& out);

// Files for bake_to_files; empty paths are not written.
struct BakeOutputs {
    std::string pnb;          // required
    std::string gltf;         // .glb or .gltf with morph targets
    std::string report_json, report_text;
    // Heat maps at maximum inhale (v_max): heatmap_prefix + "_chest.png" (s = s_max) and
    // "_stomach.png" (s = s_min), both on one colour scale.
    std::string heatmap_prefix;
    MorphTargetOptions morph;
    GltfExportOptions gltf_options;
    std::vector<BreathSample> clip;  // when not empty, the glTF gets a weights animation playing it
};

// Imports the character, bakes, and writes every output through write_file_atomic.
Status bake_to_files(const BreathingModelView& model, const std::string& character_path, const ImportOptions& import_options,
                     const BakeOptions& options, const BakeOutputs& outputs, const Progress& progress, BakeResult& out);

// Heat map picture of the character deformed by `delta` (V x 3, metres): the synth issue's
// renderer (render.hpp, render_body_views: front and left-side views, z-buffered, shaded),
// coloured by |delta| per vertex from 0 mm (blue) to max_mm (red; 0 = the largest), with a
// colour legend labelled in mm (legend_labels). The character is shifted so its lowest point
// stands at y = 0. `layout`, when given, receives where the legend went.
Image heatmap_image(const Character& c, const std::vector<float>& delta, float max_mm, const std::string& title, int height,
                    BodyViewsLayout* layout = nullptr);
// heatmap_image written as PNG through write_file_atomic.
Status write_heatmap_png(const std::string& path, const Character& c, const std::vector<float>& delta, float max_mm = 0.f,
                         const std::string& title = "", int height = 640);

// The largest |delta(s, v) - (A(s) + v B(s))| in mm of pn_collapse at this s, over v_samples v
// evenly across the table's v range (0 up to float rounding for a linear-in-v table).
double baked_collapse_error_mm(const pn_baked& b, float s, uint32_t v_samples = 65);

// Reads a breathing clip as CSV lines "time_s,s,v" ('#' comments, optional header line).
Status load_breath_csv(const std::string& path, std::vector<BreathSample>& out);
// Reads a breath clip for the glTF animation: a .pnc asset (`pneuma-bake clip` / `breath`), sampled
// at rate_hz with the runtime sampler (v made rest-relative: stored v - rest_level_l; s from the
// share curve or the clip's default share), or anything else as load_breath_csv's CSV.
Status load_breath_samples(const std::string& path, float rate_hz, std::vector<BreathSample>& out);

// Volume (litres) enclosed by a closed triangle mesh. The chest share is measured with
// TorsoRegions and chest_share (template_mesh.hpp), the project's one definition.
double triangle_mesh_volume_l(const std::vector<float>& vertices, const std::vector<uint32_t>& triangles);

// A deterministic synthetic breathing model on a procedural humanoid (torso, head, T-pose arms,
// legs, hands and feet as closed parts), for tests, the samples and `bake --model synthetic`
// until a learned model is available. Three components: chest expansion, belly push, lower-rib
// flare; G_m are the per-triangle gradients of U_m. `segments` scales the tessellation.
struct SyntheticModelOptions {
    uint32_t segments = 24;     // around each tube
    float torso_scale_x = 1.f, torso_scale_z = 1.f;  // shape variation
    float arm_down_deg = 0.f;   // 0 = T-pose; rotates the arms down about the shoulders
    bool pose = true;
};
BreathingModelView make_synthetic_model(const SyntheticModelOptions& options = {});

// The template of `model` as a character (one primitive, normalised frame = file frame), for
// exact-path bakes and tests.
Character character_from_vertices(const std::string& name, const std::vector<float>& vertices,
                                  const std::vector<uint32_t>& triangles);

}  // namespace pneuma::baker
