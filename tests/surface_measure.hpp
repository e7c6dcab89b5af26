// Independent measurements of a character's own surface, for the real-character tests and the
// figures in docs/characters.md. Written apart from the baker (no baker header, no shared code):
// a test that checks the bake's volume and chest share must not measure them with the bake's
// own code. Units: whatever the positions are in (metres gives litres below).
#pragma once

#include <cstdint>
#include <vector>

namespace pneuma::test {

// A triangle mesh with coincident vertices welded (UV seams, split primitives) and its boundary
// edges grouped into openings, each closed by a fan from the centroid of its vertices.
struct WeldedSurface {
    std::vector<uint32_t> rep;   // per input vertex: its representative (the lowest index at that point)
    std::vector<uint32_t> tri;   // triangles over representatives; triangles that collapse are dropped
    std::vector<uint32_t> open;  // boundary edges as pairs (a, b): a -> b appears, b -> a does not
    std::vector<uint32_t> open_loop;  // per boundary edge: which opening it belongs to
    uint32_t loop_count = 0;
};

// Welds vertices closer than `tolerance` (same units as xyz), keeps the triangles `keep` selects
// (all when empty), and finds the openings.
WeldedSurface weld_surface(const std::vector<float>& xyz, const std::vector<uint32_t>& triangles, double tolerance,
                           const std::vector<uint8_t>& keep = {});

// Volume enclosed by the surface with every opening capped (signed tetrahedra, caps moving with
// their loops), in cubic units / 1000 (litres for metres).
double capped_volume_l(const WeldedSurface& s, const std::vector<float>& xyz);

// Positions + deltas (both n x 3).
std::vector<float> displaced(const std::vector<float>& xyz, const std::vector<float>& delta);

// Per-vertex displacement length.
std::vector<double> lengths(const std::vector<float>& delta);

// The q-quantile (0..1) of values[i] over the indices where select[i] is set (0 when none).
double quantile(const std::vector<double>& values, const std::vector<uint8_t>& select, double q);

}  // namespace pneuma::test
