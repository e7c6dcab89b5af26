// Triangle meshes for the offline tools: a small double-precision vector type, topology checks
// (closed, 2-manifold, consistently oriented, Euler characteristic), signed volumes, triangle
// quality, and volumes of capped surface regions (the chest / stomach breathing regions).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace pneuma::baker {

struct Vec3 {
    double x = 0, y = 0, z = 0;
    Vec3() = default;
    constexpr Vec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}
    double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
    double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
    Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
    Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
    Vec3& operator*=(double s) { x *= s; y *= s; z *= s; return *this; }
};
inline Vec3 operator+(Vec3 a, const Vec3& b) { return a += b; }
inline Vec3 operator-(Vec3 a, const Vec3& b) { return a -= b; }
inline Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
inline Vec3 operator*(Vec3 a, double s) { return a *= s; }
inline Vec3 operator*(double s, Vec3 a) { return a *= s; }
inline Vec3 operator/(Vec3 a, double s) { return a *= 1.0 / s; }
inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalize(const Vec3& a) {
    const double l = length(a);
    return l > 0 ? a / l : Vec3{0, 0, 0};
}
inline Vec3 lerp(const Vec3& a, const Vec3& b, double t) { return a + (b - a) * t; }

using Triangle = std::array<uint32_t, 3>;

struct TriMesh {
    std::vector<Vec3> positions;
    std::vector<Triangle> triangles;
};

struct TopologyReport {
    size_t vertices = 0, edges = 0, faces = 0;
    size_t boundary_edges = 0;       // edges with one incident face
    size_t nonmanifold_edges = 0;    // edges with more than two incident faces
    size_t misoriented_edges = 0;    // interior edges whose two faces traverse them the same way
    size_t nonmanifold_vertices = 0; // vertices whose incident faces do not form one fan
    size_t degenerate_faces = 0;     // faces repeating a vertex index or out of range
    size_t unused_vertices = 0;
    size_t components = 0;           // connected components over faces
    long euler = 0;                  // V - E + F over used vertices
    bool closed() const { return boundary_edges == 0; }
    bool manifold() const { return nonmanifold_edges == 0 && nonmanifold_vertices == 0 && degenerate_faces == 0; }
    bool oriented() const { return misoriented_edges == 0; }
    // Closed, 2-manifold, consistently oriented, connected and of genus 0.
    bool genus0_closed_manifold() const {
        return closed() && manifold() && oriented() && components == 1 && euler == 2;
    }
    std::string summary() const;
};

// Checks the combinatorial structure of a triangle mesh.
TopologyReport check_topology(size_t vertex_count, std::span<const Triangle> triangles);

// Signed volume enclosed by a closed, outward-oriented triangle mesh (cubic units; positive
// for outward normals). Computed relative to the vertex centroid for precision.
double mesh_volume(std::span<const Vec3> positions, std::span<const Triangle> triangles);

// Total surface area.
double mesh_area(std::span<const Vec3> positions, std::span<const Triangle> triangles);

// Smallest interior angle over all triangles, in degrees.
double min_triangle_angle_deg(std::span<const Vec3> positions, std::span<const Triangle> triangles);

// Per-triangle smallest angle in degrees (same order as `triangles`).
std::vector<double> triangle_min_angles_deg(std::span<const Vec3> positions, std::span<const Triangle> triangles);

// Area-weighted vertex normals (unit length; zero for unused vertices).
std::vector<Vec3> vertex_normals(std::span<const Vec3> positions, std::span<const Triangle> triangles);

// Vertex adjacency (one-ring neighbours, sorted, unique) in compressed form.
struct Adjacency {
    std::vector<uint32_t> offsets;  // vertex_count + 1
    std::vector<uint32_t> neighbours;
    std::span<const uint32_t> of(uint32_t v) const {
        return {neighbours.data() + offsets[v], neighbours.data() + offsets[v + 1]};
    }
};
Adjacency vertex_adjacency(size_t vertex_count, std::span<const Triangle> triangles);

// A set of faces of a closed mesh, closed into a solid by caps: every connected chain of its
// boundary edges (edges shared with a face outside the set) is closed by a fan of triangles
// to the centroid of that chain's vertices. The caps follow the mesh as it deforms, so the
// region's volume is well defined for every mesh in the template's topology. Two regions that
// share a boundary chain get the same cap with opposite orientation, so their volumes add up.
struct CappedRegion {
    std::vector<uint32_t> faces;                    // indices into the mesh's triangles
    std::vector<std::array<uint32_t, 2>> boundary;  // directed boundary edges (a -> b as in the face)
    std::vector<uint32_t> loop_of_edge;             // cap (chain) index of each boundary edge
    std::vector<std::vector<uint32_t>> loop_vertices;
};

// Builds the capped region made of `faces` (indices into `triangles`).
CappedRegion make_capped_region(std::span<const Triangle> triangles, std::vector<uint32_t> faces);

// Signed volume of a capped region for the given positions (template topology).
double capped_region_volume(const CappedRegion& region, std::span<const Vec3> positions,
                            std::span<const Triangle> triangles);

}  // namespace pneuma::baker
