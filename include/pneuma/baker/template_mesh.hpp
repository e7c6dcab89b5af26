// The template mesh every registered scan is in correspondence with (paper section 3.1):
// triangles, a rigid-part label per triangle (19 parts in the paper) and the torso split into
// a chest and a stomach region. Plain data; the learner, the model file and BreathSCAPE share it.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pneuma/baker/status.hpp"
#include "pneuma/format.h"

namespace pneuma::baker {

struct TemplateMesh {
    std::vector<float> vertices;      // vertex_count x 3, metres, Y up
    std::vector<uint32_t> triangles;  // triangle_count x 3, counter-clockwise seen from outside
    std::vector<uint8_t> part;        // per triangle: index into part_names
    std::vector<uint8_t> region;      // per triangle: PN_REGION_NONE / CHEST / STOMACH
    std::vector<std::string> part_names;
    // Vertices whose centroid the Poisson reconstruction holds in place, so that breathing never
    // translates the feet. Empty: filled by resolve_anchor (see there).
    std::vector<uint32_t> anchor;

    size_t vertex_count() const { return vertices.size() / 3; }
    size_t triangle_count() const { return triangles.size() / 3; }
};

// Checks sizes, index ranges, labels (every part used, both torso regions present), finite
// coordinates, non-degenerate triangles, and that the mesh is closed, manifold and consistently
// oriented (every edge shared by exactly two triangles in opposite directions) with positive
// volume. `name` prefixes the message.
Status validate_template(const TemplateMesh& mesh, const std::string& name);

// Fills mesh.anchor when empty: the vertices of parts whose name contains "foot" or "toe"
// (case-insensitive); without such parts, the lowest 1% of vertices along Y (at least one).
void resolve_anchor(TemplateMesh& mesh);

// Volume enclosed by the mesh with these vertex positions (signed tetrahedra, paper section 3.1,
// [Santa and Kato 2013]), in litres. `positions`: vertex_count x 3 floats.
double mesh_volume_l(const TemplateMesh& mesh, const float* positions);

// ---- The chest share: the project's one definition (paper sections 3.1 and 6.2) ----------
//
// The torso is split into a chest and a stomach region (per-triangle labels). Each region is
// closed: its triangles plus, for every boundary loop (neck, arm and leg openings, the
// chest/stomach split), a fan from the loop's centroid. Each cap moves with its loop, so a rigid
// motion of a region (a breathing pose, a posture change) leaves its volume unchanged, and the
// chest and stomach share the same cap over their common boundary: their volumes add up to the
// closed torso's.
//
// The chest share of a change between two shapes (for example rest and maximum inhale) is
//     s = dV_chest / (dV_chest + dV_stomach),
// the paper's "ratio of chest volume change ... to total volume change of chest and stomach"
// (section 6.2; segments of section 3.1). synth's ground truth (Breather), learn's trial types
// and the bake's calibration and report all use TorsoRegions and chest_share, on every mesh
// with torso labels, whatever its topology (docs/learn.md, docs/characters.md).
struct TorsoVolumes {
    double chest_l = 0, stomach_l = 0;  // litres
    double torso_l() const { return chest_l + stomach_l; }
};

// dV_chest / (dV_chest + dV_stomach) from `from` to `to`; NaN when the torso's volume change
// is zero (no share is defined there).
double chest_share(const TorsoVolumes& from, const TorsoVolumes& to);

// The two closed regions of one mesh, built once per topology, evaluated per shape.
class TorsoRegions {
public:
    // triangles: triangle_count x 3; region: per triangle (PN_REGION_*). Vertices at exactly
    // the same `rest` position are welded for the boundary search, so a mesh split along UV or
    // normal seams (a glTF character) has the same boundary loops as its welded surface.
    void init(const uint32_t* triangles, size_t triangle_count, const uint8_t* region, const float* rest, size_t vertex_count);
    void init(const TemplateMesh& mesh) {
        init(mesh.triangles.data(), mesh.triangle_count(), mesh.region.data(), mesh.vertices.data(), mesh.vertex_count());
    }
    // Volumes with these positions (vertex_count x 3, metres), litres.
    TorsoVolumes volumes_l(const float* positions) const;
    TorsoVolumes volumes_l(const double* positions) const;
    // Boundary loops of region PN_REGION_CHEST or PN_REGION_STOMACH (for tests and reports).
    size_t loop_count(uint8_t region) const;

    struct Region {
        std::vector<uint32_t> faces;                      // triangle indices
        std::vector<std::array<uint32_t, 2>> boundary;    // directed boundary edges (a, b)
        std::vector<uint32_t> loop_of_edge;               // per boundary edge
        std::vector<std::vector<uint32_t>> loop_vertices; // per loop: distinct (welded) vertices
    };

private:
    template <class T>
    TorsoVolumes eval(const T* x) const;
    std::vector<uint32_t> triangles_;
    Region regions_[2];
};

// Volume of one closed torso region (see TorsoRegions), in litres.
double region_volume_l(const TemplateMesh& mesh, const float* positions, uint8_t region);

}  // namespace pneuma::baker
