// The template mesh every registered scan is in correspondence with (paper section 3.1):
// triangles, a rigid-part label per triangle (19 parts in the paper) and the torso split into
// a chest and a stomach region. Plain data; the learner, the model file and BreathSCAPE share it.
#pragma once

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

// Volume of one torso region, closed: the region's triangles plus, for every boundary loop
// (neck, arm and leg openings, the chest/stomach split), a fan from the loop's centroid, in
// litres. Each cap moves with its loop, so a rigid motion of the region (a breathing pose, a
// posture change) leaves the volume unchanged, and the chest and stomach share the same cap
// over their common boundary: their volumes add up to the closed torso's.
double region_volume_l(const TemplateMesh& mesh, const float* positions, uint8_t region);

}  // namespace pneuma::baker
