// The bake's stages and what they share (private to baker/bake/). bake_character (bake.cpp)
// runs them in order; each stage is one file:
//   classes.cpp    body classes of the template's parts and the character's vertices
//   align.cpp      the template onto the character: scale, feet, torso centre, limb segments
//   fit.cpp        non-rigid fit of the whole template onto the character's surface
//   bases.cpp      Poisson solves of G_m on a mesh of the template's topology (the character on
//                  the exact path, the fitted template on the transfer path), still parts held
//   transfer.cpp   the fitted template's bases onto the character's vertices, smoothed
//   surface.cpp    the measurement surface: the character's own body, welded, openings capped,
//                  clothes left out, chest and stomach regions
//   calibrate.cpp  weights so that the character's volume change is v and its chest share s
//   normals.cpp    normal delta bases
//   compress.cpp   the character's own principal bases (energy order), the fewest within the
//                  compression tolerance; the table and normal bases re-expressed in them
//   pose_map.cpp   the breathing pose onto the character's joints
//   write.cpp      metadata and the .pnb (write_baked)
//   fidelity.cpp   the report's figures, measured on the character from the written asset
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/joint_map.hpp"
#include "pneuma/baker/template_mesh.hpp"

namespace pneuma::baker::bake {

using Fields = std::vector<std::vector<float>>;  // per basis: n x 3 deltas (metres per unit weight)

// The surface volume and chest share are measured on: the character's own body (welded,
// openings capped, clothes left out) or, where it cannot be closed, the fitted template.
struct MeasureSurface {
    std::string kind;                // "character" or "fitted template"
    std::vector<std::string> notes;  // what was welded, capped, left out, and why
    std::vector<float> x;            // rest positions (n x 3), the vertices `tri` indexes
    std::vector<uint32_t> tri;       // the body's triangles over welded vertices
    std::vector<uint8_t> region;     // per triangle: kRegion*
    std::vector<int32_t> source_triangle;  // per triangle: the character triangle (-1: template)
    Fields d;                        // per basis, on x
    TorsoRegions torso;              // chest and stomach, closed
    TorsoRegions whole;              // the whole body as one closed region (labelled chest)
    double v0 = 0;                   // rest volume, litres
    TorsoVolumes rest;               // rest chest and stomach volumes
    uint32_t openings = 0;           // boundary loops of the body that were capped
    double opening_area_share = 0;   // capped area / surface area
    double weld_tolerance_m = 0;
};

// The character's body among its connected parts (surface.cpp, find_body): welded, with its
// openings, and which vertices belong to it (clothes and accessories are the other parts).
struct BodyPart {
    std::vector<uint32_t> tri;     // welded triangles (corner indices are representatives)
    std::vector<int32_t> source;   // the character triangle of each
    std::vector<uint8_t> vertex;   // per character vertex: on the body
    std::vector<uint8_t> clothing; // per character vertex: on a part lying on the body (clothes)
    double volume_l = 0, area = 0, cap_area = 0, weld_tolerance_m = 0;
    uint32_t openings = 0, bad_edges = 0;
    std::vector<std::string> notes;
};

// One measurement: volume change and torso changes, litres; chest share (NaN when no torso change).
struct Measure {
    double dv = 0, chest = 0, torso = 0, share = 0;
};

// Everything the stages share, filled stage by stage.
struct Context {
    const BreathingModelView& model;
    const Character& ch;
    const BakeOptions& o;
    const Progress& progress;
    BakeResult& out;
    std::string at;  // "<character>: " for errors
    uint32_t N = 0, M = 0;
    size_t TV = 0, TT = 0;

    // classes.cpp
    std::vector<uint8_t> tpl_tclass, tpl_vclass;  // BodyClass per template triangle / vertex
    std::vector<uint8_t> tpl_held;                // template vertices the Poisson solves hold still
    JointMapping jm;
    bool mapped = false, by_skin = false;
    bool exact = false;

    // surface.cpp (transfer path): the body among the character's parts
    BodyPart body;

    // align.cpp, fit.cpp: the template in the character's frame (transfer path)
    std::vector<float> fitted;  // TV x 3
    double scale = 1;           // template -> character (height)
    double torso_centre[2] = {0, 0};  // character's torso centre (x, z)

    // bases.cpp, transfer.cpp
    Fields fitted_bases;  // per basis, TV x 3 (transfer path)
    Fields deltas;        // per basis, N x 3: the character's bases

    // surface.cpp: `surface` is what calibration and report measure on; `character_surface`
    // the character's own body (transfer path; the same as `surface` when it could be closed,
    // else the best measurement on the character, reported beside the proxy's).
    MeasureSurface surface, character_surface;
    bool character_closed = false;

    Context(const BreathingModelView& m, const Character& c, const BakeOptions& opt, const Progress& p, BakeResult& r)
        : model(m), ch(c), o(opt), progress(p), out(r) {}
    bool cancelled(float fraction, const char* stage) const { return !progress.report(fraction, stage); }
    Status cancel() const { return Status::error(at + "cancelled"); }
};

// ---- Stages (in order; each returns an error naming the character) ----
Status classify_template(Context& cx);      // classes.cpp
Status map_skeleton(Context& cx);           // classes.cpp: joints, exact or transfer path
Status classify_character(Context& cx);     // classes.cpp: by skin, else after the alignment
Status find_body(Context& cx);              // surface.cpp: the body among the character's parts
Status align_template(Context& cx);         // align.cpp
Status fit_template(Context& cx);           // fit.cpp
Status solve_bases(Context& cx);            // bases.cpp
Status transfer_bases(Context& cx);         // transfer.cpp
Status build_measure_surface(Context& cx);  // surface.cpp
Status calibrate_weights(Context& cx);      // calibrate.cpp
Status normal_bases(Context& cx);           // normals.cpp
Status compress_bases(Context& cx);         // compress.cpp
Status map_pose(Context& cx);               // pose_map.cpp
Status write_asset(Context& cx);            // write.cpp
Status measure_fidelity(Context& cx);       // fidelity.cpp

// ---- Shared helpers ----
// classes.cpp: shape-based classes of the character's vertices from the nearest triangle of a
// template placed on it (`tpl_x`, template topology).
void classes_from_template(Context& cx, const std::vector<float>& tpl_x);
bool is_held_class(uint8_t body_class);  // head, hands, feet, legs: breathing leaves them still
// Per vertex: the distance to the nearest torso-class vertex, at most `limit` (0 on the torso).
std::vector<double> distance_to_torso(const std::vector<float>& x, const std::vector<uint8_t>& cls, double limit);

// surface.cpp: measurements on the measurement surface.
Measure measure_positions(const MeasureSurface& s, const std::vector<float>& x);
Measure measure_weights(const MeasureSurface& s, const std::vector<double>& w, std::vector<float>& tmp);
// Linearised volume and chest response of each basis at unit weight (central differences).
void linear_response(const MeasureSurface& s, std::vector<double>& dv, std::vector<double>& dchest);

// Vertex neighbours over triangles with vertices at the same position welded (transfer.cpp).
std::vector<std::vector<uint32_t>> welded_neighbours(const std::vector<float>& x, const std::vector<uint32_t>& tri,
                                                     std::vector<uint32_t>& weld);

}  // namespace pneuma::baker::bake
