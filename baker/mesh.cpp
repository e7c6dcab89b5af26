// Mesh topology checks, volumes, quality measures and capped regions.
#include "pneuma/baker/mesh.hpp"

#include <algorithm>
#include <numeric>

namespace pneuma::baker {

namespace {

struct EdgeRec {
    uint32_t a, b;  // a < b
    uint32_t face;
    bool forward;   // the face traverses a -> b
    bool operator<(const EdgeRec& o) const { return a != o.a ? a < o.a : (b != o.b ? b < o.b : face < o.face); }
};

uint32_t find_root(std::vector<uint32_t>& parent, uint32_t x) {
    while (parent[x] != x) {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    return x;
}

}  // namespace

std::string TopologyReport::summary() const {
    return "V=" + std::to_string(vertices) + " E=" + std::to_string(edges) + " F=" + std::to_string(faces) +
           " euler=" + std::to_string(euler) + " components=" + std::to_string(components) +
           " boundary_edges=" + std::to_string(boundary_edges) + " nonmanifold_edges=" + std::to_string(nonmanifold_edges) +
           " nonmanifold_vertices=" + std::to_string(nonmanifold_vertices) +
           " misoriented_edges=" + std::to_string(misoriented_edges) + " degenerate_faces=" + std::to_string(degenerate_faces) +
           " unused_vertices=" + std::to_string(unused_vertices);
}

TopologyReport check_topology(size_t vertex_count, std::span<const Triangle> triangles) {
    TopologyReport r;
    r.faces = triangles.size();
    std::vector<EdgeRec> edges;
    edges.reserve(triangles.size() * 3);
    std::vector<uint8_t> used(vertex_count, 0);
    std::vector<uint32_t> parent(triangles.size());
    std::iota(parent.begin(), parent.end(), 0u);
    for (size_t f = 0; f < triangles.size(); ++f) {
        const Triangle& t = triangles[f];
        if (t[0] >= vertex_count || t[1] >= vertex_count || t[2] >= vertex_count || t[0] == t[1] || t[1] == t[2] ||
            t[0] == t[2]) {
            ++r.degenerate_faces;
            continue;
        }
        for (int i = 0; i < 3; ++i) {
            used[t[i]] = 1;
            const uint32_t a = t[i], b = t[(i + 1) % 3];
            edges.push_back({std::min(a, b), std::max(a, b), (uint32_t)f, a < b});
        }
    }
    std::sort(edges.begin(), edges.end());
    for (size_t i = 0; i < edges.size();) {
        size_t j = i;
        while (j < edges.size() && edges[j].a == edges[i].a && edges[j].b == edges[i].b) ++j;
        const size_t n = j - i;
        ++r.edges;
        if (n == 1) ++r.boundary_edges;
        else if (n > 2) ++r.nonmanifold_edges;
        else {
            if (edges[i].forward == edges[i + 1].forward) ++r.misoriented_edges;
            const uint32_t ra = find_root(parent, edges[i].face), rb = find_root(parent, edges[i + 1].face);
            if (ra != rb) parent[ra] = rb;
        }
        i = j;
    }
    size_t used_count = 0;
    for (uint8_t u : used) used_count += u;
    r.vertices = used_count;
    r.unused_vertices = vertex_count - used_count;
    for (size_t f = 0; f < triangles.size(); ++f)
        if (find_root(parent, (uint32_t)f) == f) {
            const Triangle& t = triangles[f];
            if (t[0] < vertex_count && t[1] < vertex_count && t[2] < vertex_count) ++r.components;
        }
    r.euler = (long)r.vertices - (long)r.edges + (long)(r.faces - r.degenerate_faces);

    // Vertex fans: the faces around a vertex must form one edge-connected fan.
    std::vector<uint32_t> offsets(vertex_count + 1, 0);
    for (const Triangle& t : triangles)
        if (t[0] < vertex_count && t[1] < vertex_count && t[2] < vertex_count)
            for (uint32_t v : t) ++offsets[v + 1];
    for (size_t v = 0; v < vertex_count; ++v) offsets[v + 1] += offsets[v];
    std::vector<uint32_t> incident(offsets.back());
    std::vector<uint32_t> fill(offsets.begin(), offsets.end() - 1);
    for (size_t f = 0; f < triangles.size(); ++f) {
        const Triangle& t = triangles[f];
        if (t[0] < vertex_count && t[1] < vertex_count && t[2] < vertex_count)
            for (uint32_t v : t) incident[fill[v]++] = (uint32_t)f;
    }
    std::vector<uint32_t> local;
    for (size_t v = 0; v < vertex_count; ++v) {
        const uint32_t b = offsets[v], e = offsets[v + 1];
        if (e - b < 2) continue;
        local.resize(e - b);
        std::iota(local.begin(), local.end(), 0u);
        for (uint32_t i = b; i < e; ++i)
            for (uint32_t j = i + 1; j < e; ++j) {
                const Triangle& ti = triangles[incident[i]];
                const Triangle& tj = triangles[incident[j]];
                bool share = false;
                for (uint32_t x : ti)
                    if (x != v)
                        for (uint32_t y : tj)
                            if (x == y) share = true;
                if (share) {
                    const uint32_t ra = find_root(local, i - b), rb = find_root(local, j - b);
                    if (ra != rb) local[ra] = rb;
                }
            }
        size_t roots = 0;
        for (uint32_t i = 0; i < e - b; ++i) roots += find_root(local, i) == i;
        if (roots > 1) ++r.nonmanifold_vertices;
    }
    return r;
}

double mesh_volume(std::span<const Vec3> p, std::span<const Triangle> triangles) {
    Vec3 c{0, 0, 0};
    for (const Vec3& q : p) c += q;
    if (!p.empty()) c = c / double(p.size());
    double v = 0;
    for (const Triangle& t : triangles) v += dot(p[t[0]] - c, cross(p[t[1]] - c, p[t[2]] - c));
    return v / 6.0;
}

double mesh_area(std::span<const Vec3> p, std::span<const Triangle> triangles) {
    double a = 0;
    for (const Triangle& t : triangles) a += 0.5 * length(cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]));
    return a;
}

std::vector<double> triangle_min_angles_deg(std::span<const Vec3> p, std::span<const Triangle> triangles) {
    std::vector<double> out(triangles.size());
    for (size_t f = 0; f < triangles.size(); ++f) {
        const Triangle& t = triangles[f];
        double m = 180;
        for (int i = 0; i < 3; ++i) {
            const Vec3 e1 = p[t[(i + 1) % 3]] - p[t[i]], e2 = p[t[(i + 2) % 3]] - p[t[i]];
            const double ang = std::atan2(length(cross(e1, e2)), dot(e1, e2)) * 180.0 / M_PI;
            m = std::min(m, ang);
        }
        out[f] = m;
    }
    return out;
}

double min_triangle_angle_deg(std::span<const Vec3> p, std::span<const Triangle> triangles) {
    double m = 180;
    for (double a : triangle_min_angles_deg(p, triangles)) m = std::min(m, a);
    return m;
}

std::vector<Vec3> vertex_normals(std::span<const Vec3> p, std::span<const Triangle> triangles) {
    std::vector<Vec3> n(p.size());
    for (const Triangle& t : triangles) {
        const Vec3 fn = cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]);
        for (uint32_t v : t) n[v] += fn;
    }
    for (Vec3& q : n) q = normalize(q);
    return n;
}

Adjacency vertex_adjacency(size_t vertex_count, std::span<const Triangle> triangles) {
    std::vector<std::vector<uint32_t>> lists(vertex_count);
    for (const Triangle& t : triangles)
        for (int i = 0; i < 3; ++i) {
            lists[t[i]].push_back(t[(i + 1) % 3]);
            lists[t[i]].push_back(t[(i + 2) % 3]);
        }
    Adjacency a;
    a.offsets.resize(vertex_count + 1, 0);
    for (size_t v = 0; v < vertex_count; ++v) {
        auto& l = lists[v];
        std::sort(l.begin(), l.end());
        l.erase(std::unique(l.begin(), l.end()), l.end());
        a.offsets[v + 1] = a.offsets[v] + (uint32_t)l.size();
    }
    a.neighbours.reserve(a.offsets.back());
    for (auto& l : lists) a.neighbours.insert(a.neighbours.end(), l.begin(), l.end());
    return a;
}

CappedRegion make_capped_region(std::span<const Triangle> triangles, std::vector<uint32_t> faces) {
    CappedRegion r;
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    r.faces = std::move(faces);
    // Directed edges of the region; an edge is on the boundary when its reverse is absent.
    std::vector<std::array<uint32_t, 2>> directed;
    for (uint32_t f : r.faces)
        for (int i = 0; i < 3; ++i) directed.push_back({triangles[f][i], triangles[f][(i + 1) % 3]});
    std::vector<std::array<uint32_t, 2>> sorted = directed;
    std::sort(sorted.begin(), sorted.end());
    for (const auto& e : directed)
        if (!std::binary_search(sorted.begin(), sorted.end(), std::array<uint32_t, 2>{e[1], e[0]})) r.boundary.push_back(e);
    // Chains: connected components of boundary vertices.
    std::vector<uint32_t> verts;
    for (const auto& e : r.boundary) {
        verts.push_back(e[0]);
        verts.push_back(e[1]);
    }
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    auto index_of = [&](uint32_t v) { return (uint32_t)(std::lower_bound(verts.begin(), verts.end(), v) - verts.begin()); };
    std::vector<uint32_t> parent(verts.size());
    std::iota(parent.begin(), parent.end(), 0u);
    for (const auto& e : r.boundary) {
        const uint32_t a = find_root(parent, index_of(e[0])), b = find_root(parent, index_of(e[1]));
        if (a != b) parent[a] = b;
    }
    std::vector<uint32_t> loop_id(verts.size(), UINT32_MAX);
    size_t loops = 0;
    for (size_t i = 0; i < verts.size(); ++i) {
        const uint32_t root = find_root(parent, (uint32_t)i);
        if (loop_id[root] == UINT32_MAX) loop_id[root] = (uint32_t)loops++;
    }
    r.loop_vertices.resize(loops);
    for (size_t i = 0; i < verts.size(); ++i) r.loop_vertices[loop_id[find_root(parent, (uint32_t)i)]].push_back(verts[i]);
    for (const auto& e : r.boundary) r.loop_of_edge.push_back(loop_id[find_root(parent, index_of(e[0]))]);
    return r;
}

double capped_region_volume(const CappedRegion& region, std::span<const Vec3> p, std::span<const Triangle> triangles) {
    // Reference point: the mean of the cap centroids (or of the first face) keeps sums small.
    std::vector<Vec3> centroids(region.loop_vertices.size());
    for (size_t l = 0; l < centroids.size(); ++l) {
        Vec3 c{0, 0, 0};
        for (uint32_t v : region.loop_vertices[l]) c += p[v];
        centroids[l] = c / double(region.loop_vertices[l].size());
    }
    Vec3 ref = region.faces.empty() ? Vec3{} : p[triangles[region.faces[0]][0]];
    double vol = 0;
    for (uint32_t f : region.faces) {
        const Triangle& t = triangles[f];
        vol += dot(p[t[0]] - ref, cross(p[t[1]] - ref, p[t[2]] - ref));
    }
    for (size_t i = 0; i < region.boundary.size(); ++i) {
        const Vec3& c = centroids[region.loop_of_edge[i]];
        const Vec3& a = p[region.boundary[i][0]];
        const Vec3& b = p[region.boundary[i][1]];
        vol += dot(b - ref, cross(a - ref, c - ref));  // cap triangle (b, a, c)
    }
    return vol / 6.0;
}

}  // namespace pneuma::baker
