// Independent surface measurements (surface_measure.hpp).
#include "surface_measure.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <unordered_map>

namespace pneuma::test {

namespace {

int64_t cell_key(int64_t x, int64_t y, int64_t z) { return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791); }

uint32_t find_root(std::vector<uint32_t>& parent, uint32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
}

}  // namespace

WeldedSurface weld_surface(const std::vector<float>& xyz, const std::vector<uint32_t>& triangles, double tolerance,
                           const std::vector<uint8_t>& keep) {
    WeldedSurface s;
    const size_t n = xyz.size() / 3;
    s.rep.resize(n);
    // Grid of cells `tolerance` wide; a vertex joins the first earlier vertex within tolerance in
    // its own or a neighbouring cell.
    std::unordered_map<int64_t, std::vector<uint32_t>> grid;
    const double inv = tolerance > 0 ? 1.0 / tolerance : 1e12;
    for (uint32_t v = 0; v < n; ++v) {
        const int64_t c[3] = {(int64_t)std::floor(xyz[v * 3] * inv), (int64_t)std::floor(xyz[v * 3 + 1] * inv),
                              (int64_t)std::floor(xyz[v * 3 + 2] * inv)};
        uint32_t found = v;
        for (int dx = -1; dx <= 1 && found == v; ++dx)
            for (int dy = -1; dy <= 1 && found == v; ++dy)
                for (int dz = -1; dz <= 1 && found == v; ++dz) {
                    auto it = grid.find(cell_key(c[0] + dx, c[1] + dy, c[2] + dz));
                    if (it == grid.end()) continue;
                    for (uint32_t w : it->second) {
                        double d2 = 0;
                        for (int k = 0; k < 3; ++k) d2 += (xyz[v * 3 + k] - xyz[w * 3 + k]) * (double)(xyz[v * 3 + k] - xyz[w * 3 + k]);
                        if (d2 <= tolerance * tolerance) {
                            found = w;
                            break;
                        }
                    }
                }
        s.rep[v] = found;
        if (found == v) grid[cell_key(c[0], c[1], c[2])].push_back(v);
    }
    for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
        if (!keep.empty() && !keep[t / 3]) continue;
        const uint32_t a = s.rep[triangles[t]], b = s.rep[triangles[t + 1]], c = s.rep[triangles[t + 2]];
        if (a == b || b == c || a == c) continue;
        s.tri.insert(s.tri.end(), {a, b, c});
    }
    // Boundary edges: directed edges whose reverse is absent (a multiset count, so a doubled
    // edge with one reverse leaves one boundary edge).
    std::map<std::pair<uint32_t, uint32_t>, int> count;
    for (size_t t = 0; t < s.tri.size(); t += 3)
        for (int k = 0; k < 3; ++k) ++count[{s.tri[t + k], s.tri[t + (k + 1) % 3]}];
    for (const auto& [e, c] : count) {
        auto r = count.find({e.second, e.first});
        const int extra = c - (r == count.end() ? 0 : r->second);
        for (int i = 0; i < extra; ++i) s.open.insert(s.open.end(), {e.first, e.second});
    }
    // Openings: connected groups of boundary edges.
    std::vector<uint32_t> parent(n);
    std::iota(parent.begin(), parent.end(), 0u);
    for (size_t i = 0; i < s.open.size(); i += 2) {
        const uint32_t a = find_root(parent, s.open[i]), b = find_root(parent, s.open[i + 1]);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
    std::map<uint32_t, uint32_t> loop_of_root;
    for (size_t i = 0; i < s.open.size(); i += 2) {
        const uint32_t r = find_root(parent, s.open[i]);
        auto it = loop_of_root.find(r);
        if (it == loop_of_root.end()) it = loop_of_root.emplace(r, (uint32_t)loop_of_root.size()).first;
        s.open_loop.push_back(it->second);
    }
    s.loop_count = (uint32_t)loop_of_root.size();
    return s;
}

double capped_volume_l(const WeldedSurface& s, const std::vector<float>& xyz) {
    auto p = [&](uint32_t v, int k) { return (double)xyz[size_t(v) * 3 + k]; };
    auto det = [&](const double a[3], const double b[3], const double c[3]) {
        return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
    };
    // Relative to a point near the mesh, so large coordinates do not cancel digits.
    double o[3] = {0, 0, 0};
    if (!s.tri.empty())
        for (int k = 0; k < 3; ++k) o[k] = p(s.tri[0], k);
    double vol = 0;
    for (size_t t = 0; t < s.tri.size(); t += 3) {
        double a[3], b[3], c[3];
        for (int k = 0; k < 3; ++k) a[k] = p(s.tri[t], k) - o[k], b[k] = p(s.tri[t + 1], k) - o[k], c[k] = p(s.tri[t + 2], k) - o[k];
        vol += det(a, b, c);
    }
    // Caps: centroid of each opening's vertices (each boundary edge's start vertex once).
    std::vector<std::array<double, 4>> cen(s.loop_count, {0, 0, 0, 0});
    for (size_t i = 0; i < s.open.size(); i += 2) {
        auto& c = cen[s.open_loop[i / 2]];
        for (int k = 0; k < 3; ++k) c[k] += p(s.open[i], k) - o[k];
        c[3] += 1;
    }
    for (size_t i = 0; i < s.open.size(); i += 2) {
        const auto& c = cen[s.open_loop[i / 2]];
        const double cc[3] = {c[0] / c[3], c[1] / c[3], c[2] / c[3]};
        double a[3], b[3];
        for (int k = 0; k < 3; ++k) a[k] = p(s.open[i], k) - o[k], b[k] = p(s.open[i + 1], k) - o[k];
        vol += det(cc, b, a);  // the cap runs the opening the other way round
    }
    return vol / 6.0 * 1000.0;
}

std::vector<float> displaced(const std::vector<float>& xyz, const std::vector<float>& delta) {
    std::vector<float> out(xyz.size());
    for (size_t i = 0; i < xyz.size(); ++i) out[i] = xyz[i] + delta[i];
    return out;
}

std::vector<double> lengths(const std::vector<float>& d) {
    std::vector<double> out(d.size() / 3);
    for (size_t i = 0; i < out.size(); ++i)
        out[i] = std::sqrt((double)d[i * 3] * d[i * 3] + (double)d[i * 3 + 1] * d[i * 3 + 1] + (double)d[i * 3 + 2] * d[i * 3 + 2]);
    return out;
}

double quantile(const std::vector<double>& values, const std::vector<uint8_t>& select, double q) {
    std::vector<double> v;
    for (size_t i = 0; i < values.size(); ++i)
        if (select[i]) v.push_back(values[i]);
    if (v.empty()) return 0;
    const size_t k = std::min(v.size() - 1, (size_t)std::floor(q * (v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[k];
}

}  // namespace pneuma::test
