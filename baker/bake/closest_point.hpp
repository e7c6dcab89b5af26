// Private geometry helpers of the bake (not installed): closest points on triangle sets.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace pneuma::baker::detail {

struct ClosestHit {
    int32_t triangle = -1;
    float bary[3] = {0, 0, 0};
    float distance = 0;
};

// Uniform grid over a subset of a mesh's triangles, for exact closest-point queries.
class TriangleGrid {
public:
    // vertices V x 3; triangles T x 3; `subset` lists the triangles to index (empty: all).
    void build(const std::vector<float>* vertices, const std::vector<uint32_t>* triangles, const std::vector<uint32_t>& subset);
    bool empty() const { return count_ == 0; }
    ClosestHit closest(const float p[3]) const;

private:
    const std::vector<float>* v_ = nullptr;
    const std::vector<uint32_t>* t_ = nullptr;
    size_t count_ = 0;
    float lo_[3] = {0, 0, 0}, cell_ = 1;
    int dim_[3] = {1, 1, 1};
    std::vector<uint32_t> start_, items_;
    float tri_distance(uint32_t t, const float p[3], float bary[3]) const;
};

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5):
// squared distance and barycentric coordinates.
float closest_on_triangle(const float p[3], const float a[3], const float b[3], const float c[3], float bary[3]);

}  // namespace pneuma::baker::detail
