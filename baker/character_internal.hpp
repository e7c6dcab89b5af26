// Private helpers shared by the character importers and writers (not installed).
#pragma once

#include <array>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "pneuma/baker/character.hpp"
#include "pneuma/baker/joint_map.hpp"

namespace pneuma::baker::detail {

using Mat4 = std::array<double, 16>;  // column-major
using Mat3 = std::array<double, 9>;   // column-major
using Vec3 = std::array<double, 3>;

inline Mat4 mat4_identity() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }
inline Mat3 mat3_identity() { return {1, 0, 0, 0, 1, 0, 0, 0, 1}; }

inline Mat4 mul(const Mat4& a, const Mat4& b) {
    Mat4 r{};
    for (int c = 0; c < 4; ++c)
        for (int rr = 0; rr < 4; ++rr) {
            double s = 0;
            for (int k = 0; k < 4; ++k) s += a[k * 4 + rr] * b[c * 4 + k];
            r[c * 4 + rr] = s;
        }
    return r;
}
inline Mat3 mul(const Mat3& a, const Mat3& b) {
    Mat3 r{};
    for (int c = 0; c < 3; ++c)
        for (int rr = 0; rr < 3; ++rr) {
            double s = 0;
            for (int k = 0; k < 3; ++k) s += a[k * 3 + rr] * b[c * 3 + k];
            r[c * 3 + rr] = s;
        }
    return r;
}
inline Vec3 mul(const Mat3& a, const Vec3& v) {
    return {a[0] * v[0] + a[3] * v[1] + a[6] * v[2], a[1] * v[0] + a[4] * v[1] + a[7] * v[2],
            a[2] * v[0] + a[5] * v[1] + a[8] * v[2]};
}
inline Vec3 transform_point(const Mat4& m, const Vec3& p) {
    return {m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12], m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
            m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14]};
}
inline Mat3 linear_part(const Mat4& m) { return {m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]}; }
inline Mat3 transpose(const Mat3& a) { return {a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]}; }
inline double det(const Mat3& a) {
    return a[0] * (a[4] * a[8] - a[7] * a[5]) - a[3] * (a[1] * a[8] - a[7] * a[2]) + a[6] * (a[1] * a[5] - a[4] * a[2]);
}
// Inverse; returns false (and identity) when singular.
inline bool inverse(const Mat3& a, Mat3& r) {
    const double d = det(a);
    if (!(std::fabs(d) > 1e-300) || !std::isfinite(d)) {
        r = mat3_identity();
        return false;
    }
    const double i = 1.0 / d;
    r = {(a[4] * a[8] - a[5] * a[7]) * i, (a[2] * a[7] - a[1] * a[8]) * i, (a[1] * a[5] - a[2] * a[4]) * i,
         (a[5] * a[6] - a[3] * a[8]) * i, (a[0] * a[8] - a[2] * a[6]) * i, (a[2] * a[3] - a[0] * a[5]) * i,
         (a[3] * a[7] - a[4] * a[6]) * i, (a[1] * a[6] - a[0] * a[7]) * i, (a[0] * a[4] - a[1] * a[3]) * i};
    return true;
}
inline Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline double length(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }

// TRS (quaternion x, y, z, w) -> column-major matrix.
Mat4 trs_matrix(const std::array<double, 3>& t, const std::array<double, 4>& q, const std::array<double, 3>& s);
Mat4 node_local_matrix(const CharacterNode& n);

// Area-weighted vertex normals over `indices` for vertices [first, first + count) of the
// flattened xyz array `pos`, written into `nrm` (same layout); vertices on no triangle get +Y.
void compute_normals(std::span<const float> pos, std::span<const uint32_t> indices, uint32_t first, uint32_t count,
                     std::span<float> nrm);

// Computes node world matrices and checks the hierarchy (indices in range, one parent each,
// no cycles). `name` labels errors.
Status resolve_hierarchy(std::vector<CharacterNode>& nodes, const std::string& name);

Status import_gltf(std::span<const uint8_t> bytes, const std::string& name, const std::string& base_dir, bool binary,
                   const ImportOptions& options, Character& out);
Status import_obj(std::span<const uint8_t> bytes, const std::string& name, const ImportOptions& options, Character& out);

// Up and forward axes of a character from its shape (character_orientation.cpp), for files whose
// skeleton does not decide them; a given axis (not Auto) is kept. `reason` says what was measured.
struct ShapeOrientation {
    Axis up = Axis::PosY, forward = Axis::PosZ;
    bool ambiguous_up = false, ambiguous_forward = false;
    std::string reason;
};
ShapeOrientation shape_orientation(const std::vector<float>& file_positions, Axis given_up, Axis given_forward);

// The humanoid joints of a skeleton read off its joint tree and joint positions, for joints
// whose names match no convention (joint_structure.cpp). `joints` are the skins' joint nodes.
// Fills m (node per canonical joint) or returns false with `why`.
bool map_joints_by_structure(const Character& c, const std::vector<int>& joints, std::array<int, kCanonicalJointCount>& m, std::string& why);

// The file stem of a path ("a/b/hero.glb" -> "hero").
std::string file_stem(const std::string& path);

}  // namespace pneuma::baker::detail
