// Template mesh checks, anchoring and volumes (paper section 3.1).
#include "pneuma/baker/template_mesh.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <unordered_map>

namespace pneuma::baker {

Status validate_template(const TemplateMesh& m, const std::string& name) {
    const size_t V = m.vertex_count(), F = m.triangle_count();
    if (m.vertices.size() % 3 || V < 4) return Status::error(name + ": template needs at least 4 vertices (x, y, z each)");
    if (V > PN_MODEL_MAX_VERTICES) return Status::error(name + ": template has " + std::to_string(V) + " vertices (limit 2^24)");
    if (m.triangles.size() % 3 || F < 4) return Status::error(name + ": template needs at least 4 triangles");
    if (F > PN_MODEL_MAX_TRIANGLES) return Status::error(name + ": template has too many triangles");
    if (m.part.size() != F) return Status::error(name + ": part labels: " + std::to_string(m.part.size()) + " given, one per triangle (" + std::to_string(F) + ") expected");
    if (m.region.size() != F) return Status::error(name + ": torso region labels: " + std::to_string(m.region.size()) + " given, one per triangle (" + std::to_string(F) + ") expected");
    const size_t P = m.part_names.size();
    if (P < 1 || P > PN_MODEL_MAX_PARTS) return Status::error(name + ": part_names: 1..255 parts expected, got " + std::to_string(P));
    for (size_t p = 0; p < P; ++p)
        if (m.part_names[p].empty() || m.part_names[p].size() >= PN_JOINT_NAME_SIZE)
            return Status::error(name + ": part name " + std::to_string(p) + " must have 1..47 bytes");
    for (float x : m.vertices)
        if (!std::isfinite(x)) return Status::error(name + ": template vertex coordinate is not finite");
    std::vector<uint32_t> part_use(P, 0);
    bool chest = false, stomach = false;
    for (size_t t = 0; t < F; ++t) {
        if (m.part[t] >= P) return Status::error(name + ": triangle " + std::to_string(t) + " has part " + std::to_string(m.part[t]) + " (>= part count " + std::to_string(P) + ")");
        if (m.region[t] > PN_REGION_STOMACH) return Status::error(name + ": triangle " + std::to_string(t) + " has torso region " + std::to_string(m.region[t]) + " (0 none, 1 chest, 2 stomach)");
        part_use[m.part[t]]++;
        chest |= m.region[t] == PN_REGION_CHEST;
        stomach |= m.region[t] == PN_REGION_STOMACH;
    }
    for (size_t p = 0; p < P; ++p)
        if (!part_use[p]) return Status::error(name + ": part '" + m.part_names[p] + "' has no triangles");
    if (!chest || !stomach) return Status::error(name + ": the torso needs both a chest (1) and a stomach (2) region");
    // Closed, manifold, consistently oriented: each directed edge once, and its reverse once.
    std::unordered_map<uint64_t, uint32_t> directed;
    directed.reserve(F * 3);
    for (size_t t = 0; t < F; ++t) {
        const uint32_t* tri = &m.triangles[t * 3];
        for (int e = 0; e < 3; ++e) {
            const uint32_t a = tri[e], b = tri[(e + 1) % 3];
            if (a >= V || b >= V) return Status::error(name + ": triangle " + std::to_string(t) + " references vertex " + std::to_string(std::max(a, b)) + " (>= vertex count " + std::to_string(V) + ")");
            if (a == b) return Status::error(name + ": triangle " + std::to_string(t) + " repeats a vertex");
            if (!directed.emplace((uint64_t(a) << 32) | b, (uint32_t)t).second)
                return Status::error(name + ": edge " + std::to_string(a) + "-" + std::to_string(b) + " is used twice in the same direction (non-manifold or inconsistently oriented) at triangle " + std::to_string(t));
        }
        const float* p0 = &m.vertices[tri[0] * 3];
        const float* p1 = &m.vertices[tri[1] * 3];
        const float* p2 = &m.vertices[tri[2] * 3];
        const double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
        const double e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
        const double c[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        if (std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) < 1e-14)
            return Status::error(name + ": triangle " + std::to_string(t) + " is degenerate (zero area)");
    }
    for (const auto& [key, t] : directed) {
        const uint64_t rev = ((key & 0xFFFFFFFFu) << 32) | (key >> 32);
        if (!directed.count(rev))
            return Status::error(name + ": the template is not closed: edge " + std::to_string(key >> 32) + "-" + std::to_string(key & 0xFFFFFFFFu) + " of triangle " + std::to_string(t) + " has no opposite triangle");
    }
    std::vector<uint8_t> used(V, 0);
    for (uint32_t i : m.triangles) used[i] = 1;
    for (size_t i = 0; i < V; ++i)
        if (!used[i]) return Status::error(name + ": vertex " + std::to_string(i) + " is in no triangle");
    for (uint32_t a : m.anchor)
        if (a >= V) return Status::error(name + ": anchor vertex " + std::to_string(a) + " out of range");
    if (mesh_volume_l(m, m.vertices.data()) <= 0)
        return Status::error(name + ": the template encloses a non-positive volume (triangles must be counter-clockwise seen from outside)");
    return {};
}

void resolve_anchor(TemplateMesh& m) {
    if (!m.anchor.empty()) return;
    const size_t V = m.vertex_count(), F = m.triangle_count();
    std::vector<uint8_t> foot_part(m.part_names.size(), 0);
    bool any = false;
    for (size_t p = 0; p < m.part_names.size(); ++p) {
        std::string n = m.part_names[p];
        for (char& c : n) c = (char)std::tolower((unsigned char)c);
        foot_part[p] = n.find("foot") != std::string::npos || n.find("toe") != std::string::npos;
        any |= foot_part[p] != 0;
    }
    std::vector<uint8_t> mark(V, 0);
    if (any) {
        for (size_t t = 0; t < F && t < m.part.size(); ++t)
            if (m.part[t] < foot_part.size() && foot_part[m.part[t]])
                for (int k = 0; k < 3; ++k) mark[m.triangles[t * 3 + k]] = 1;
    } else {
        std::vector<uint32_t> order(V);
        for (size_t i = 0; i < V; ++i) order[i] = (uint32_t)i;
        std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return m.vertices[a * 3 + 1] < m.vertices[b * 3 + 1]; });
        const size_t n = std::max<size_t>(1, V / 100);
        for (size_t i = 0; i < n && i < V; ++i) mark[order[i]] = 1;
    }
    for (size_t i = 0; i < V; ++i)
        if (mark[i]) m.anchor.push_back((uint32_t)i);
}

double mesh_volume_l(const TemplateMesh& m, const float* x) {
    double vol = 0;
    const size_t F = m.triangle_count();
    for (size_t t = 0; t < F; ++t) {
        const float* a = x + size_t(m.triangles[t * 3]) * 3;
        const float* b = x + size_t(m.triangles[t * 3 + 1]) * 3;
        const float* c = x + size_t(m.triangles[t * 3 + 2]) * 3;
        // a . (b x c) / 6: signed volume of the tetrahedron (origin, a, b, c)
        vol += (double)a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) + (double)a[1] * ((double)b[2] * c[0] - (double)b[0] * c[2]) +
               (double)a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0]);
    }
    return vol / 6.0 * 1000.0;
}

double chest_share(const TorsoVolumes& from, const TorsoVolumes& to) {
    const double dc = to.chest_l - from.chest_l, dt = to.torso_l() - from.torso_l();
    return dt != 0 ? dc / dt : std::nan("");
}

void TorsoRegions::init(const uint32_t* tri, size_t F, const uint8_t* region, const float* rest, size_t V) {
    triangles_.assign(tri, tri + F * 3);
    // Weld: every vertex maps to the lowest-numbered vertex at exactly its rest position.
    std::vector<uint32_t> order(V), weld(V);
    for (size_t i = 0; i < V; ++i) order[i] = (uint32_t)i;
    auto key = [&](uint32_t i) { return std::array<float, 3>{rest[i * 3], rest[i * 3 + 1], rest[i * 3 + 2]}; };
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key(a) < key(b); });
    for (size_t k = 0; k < V; ++k) weld[order[k]] = (k > 0 && key(order[k]) == key(order[k - 1])) ? weld[order[k - 1]] : order[k];
    for (int r = 0; r < 2; ++r) {
        const uint8_t label = r == 0 ? PN_REGION_CHEST : PN_REGION_STOMACH;
        Region& g = regions_[r];
        g = Region{};
        for (size_t t = 0; t < F; ++t)
            if (region[t] == label) g.faces.push_back((uint32_t)t);
        // Directed edges of the region (welded ids); an edge is on the boundary when its reverse
        // is absent from the region.
        std::vector<std::array<uint32_t, 2>> directed;
        directed.reserve(g.faces.size() * 3);
        for (uint32_t t : g.faces)
            for (int e = 0; e < 3; ++e) {
                const uint32_t a = weld[tri[t * 3 + e]], b = weld[tri[t * 3 + (e + 1) % 3]];
                if (a != b) directed.push_back({a, b});
            }
        std::vector<std::array<uint32_t, 2>> sorted = directed;
        std::sort(sorted.begin(), sorted.end());
        for (const auto& e : directed)
            if (!std::binary_search(sorted.begin(), sorted.end(), std::array<uint32_t, 2>{e[1], e[0]})) g.boundary.push_back(e);
        // Loops: connected components of the boundary edges (union-find over their vertices).
        std::unordered_map<uint32_t, uint32_t> parent;
        auto find = [&](uint32_t i) {
            auto it = parent.find(i);
            if (it == parent.end()) return parent[i] = i;
            while (parent[i] != i) i = parent[i] = parent[parent[i]];
            return i;
        };
        for (const auto& e : g.boundary) {
            const uint32_t a = find(e[0]), b = find(e[1]);
            if (a != b) parent[std::max(a, b)] = std::min(a, b);
        }
        std::vector<uint32_t> verts;
        for (const auto& e : g.boundary) verts.push_back(e[0]), verts.push_back(e[1]);
        std::sort(verts.begin(), verts.end());
        verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
        std::unordered_map<uint32_t, uint32_t> loop_of_root;
        for (uint32_t v : verts) {  // ascending vertex order: loop numbering is deterministic
            const uint32_t root = find(v);
            auto [it, fresh] = loop_of_root.emplace(root, (uint32_t)g.loop_vertices.size());
            if (fresh) g.loop_vertices.emplace_back();
            g.loop_vertices[it->second].push_back(v);
        }
        for (const auto& e : g.boundary) g.loop_of_edge.push_back(loop_of_root[find(e[0])]);
    }
}

size_t TorsoRegions::loop_count(uint8_t region) const {
    return region == PN_REGION_CHEST ? regions_[0].loop_vertices.size() : region == PN_REGION_STOMACH ? regions_[1].loop_vertices.size() : 0;
}

template <class T>
TorsoVolumes TorsoRegions::eval(const T* x) const {
    double out[2] = {0, 0};
    for (int r = 0; r < 2; ++r) {
        const Region& g = regions_[r];
        if (g.faces.empty()) continue;
        auto pos = [&](uint32_t i, double* p) {
            for (int k = 0; k < 3; ++k) p[k] = (double)x[size_t(i) * 3 + k];
        };
        // Signed tetrahedra from a reference point on the region (small sums); the surface is
        // closed, so the result does not depend on it.
        double o[3];
        pos(triangles_[g.faces[0] * 3], o);
        auto cone = [&](const double* p0, const double* p1, const double* p2) {
            const double a[3] = {p0[0] - o[0], p0[1] - o[1], p0[2] - o[2]}, b[3] = {p1[0] - o[0], p1[1] - o[1], p1[2] - o[2]},
                         c[3] = {p2[0] - o[0], p2[1] - o[1], p2[2] - o[2]};
            return a[0] * (b[1] * c[2] - b[2] * c[1]) + a[1] * (b[2] * c[0] - b[0] * c[2]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
        };
        double vol = 0, p0[3], p1[3], p2[3];
        for (uint32_t t : g.faces) {
            pos(triangles_[t * 3], p0);
            pos(triangles_[t * 3 + 1], p1);
            pos(triangles_[t * 3 + 2], p2);
            vol += cone(p0, p1, p2);
        }
        std::vector<std::array<double, 3>> apex(g.loop_vertices.size());
        for (size_t l = 0; l < apex.size(); ++l) {
            double c[3] = {0, 0, 0}, p[3];
            for (uint32_t v : g.loop_vertices[l]) {
                pos(v, p);
                for (int k = 0; k < 3; ++k) c[k] += p[k];
            }
            for (int k = 0; k < 3; ++k) apex[l][k] = c[k] / double(g.loop_vertices[l].size());
        }
        for (size_t e = 0; e < g.boundary.size(); ++e) {  // cap triangle (b, a, apex)
            pos(g.boundary[e][1], p0);
            pos(g.boundary[e][0], p1);
            vol += cone(p0, p1, apex[g.loop_of_edge[e]].data());
        }
        out[r] = vol / 6.0 * 1000.0;
    }
    return {out[0], out[1]};
}

TorsoVolumes TorsoRegions::volumes_l(const float* x) const { return eval(x); }
TorsoVolumes TorsoRegions::volumes_l(const double* x) const { return eval(x); }

double region_volume_l(const TemplateMesh& m, const float* x, uint8_t region) {
    TorsoRegions t;
    t.init(m);
    const TorsoVolumes v = t.volumes_l(x);
    return region == PN_REGION_CHEST ? v.chest_l : region == PN_REGION_STOMACH ? v.stomach_l : 0.0;
}

}  // namespace pneuma::baker
