// Marching tetrahedra and isotropic remeshing onto an implicit surface.
//
// Why this design: the procedural body is an implicit surface, so topology (closed, genus 0)
// comes from the field, and triangle quality and vertex count come from the remesher. Each
// remeshing pass works on a fresh adjacency; an operation locks every vertex whose incident
// faces it changes, so later operations of the same pass never read stale adjacency.
#include "remesh.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <thread>
#include <unordered_map>

namespace pneuma::baker::detail {

namespace {

uint32_t find_root(std::vector<uint32_t>& parent, uint32_t x) {
    while (parent[x] != x) {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    return x;
}

void keep_largest_component(TriMesh& m) {
    std::vector<uint32_t> parent(m.positions.size());
    std::iota(parent.begin(), parent.end(), 0u);
    for (const Triangle& t : m.triangles)
        for (int i = 0; i < 3; ++i) {
            const uint32_t a = find_root(parent, t[i]), b = find_root(parent, t[(i + 1) % 3]);
            if (a != b) parent[a] = b;
        }
    std::vector<uint32_t> count(m.positions.size(), 0);
    for (const Triangle& t : m.triangles) ++count[find_root(parent, t[0])];
    const uint32_t best = (uint32_t)(std::max_element(count.begin(), count.end()) - count.begin());
    std::vector<Triangle> kept;
    for (const Triangle& t : m.triangles)
        if (find_root(parent, t[0]) == best) kept.push_back(t);
    m.triangles.swap(kept);
}

void compact(TriMesh& m) {
    std::vector<uint32_t> remap(m.positions.size(), UINT32_MAX);
    std::vector<Vec3> p;
    for (Triangle& t : m.triangles)
        for (uint32_t& v : t) {
            if (remap[v] == UINT32_MAX) {
                remap[v] = (uint32_t)p.size();
                p.push_back(m.positions[v]);
            }
            v = remap[v];
        }
    m.positions.swap(p);
}

Vec3 gradient(const ScalarField& f, const Vec3& p, double fp, double h = 1e-5) {
    return Vec3{f({p.x + h, p.y, p.z}) - fp, f({p.x, p.y + h, p.z}) - fp, f({p.x, p.y, p.z + h}) - fp} / h;
}

}  // namespace

Vec3 project_to_surface(const ScalarField& field, Vec3 p) {
    for (int it = 0; it < 4; ++it) {
        const double v = field(p);
        if (std::fabs(v) < 2e-6) break;
        const Vec3 g = gradient(field, p, v);
        const double g2 = dot(g, g);
        if (g2 < 1e-12) break;
        Vec3 step = g * (v / g2);
        const double len = length(step);
        if (len > 0.01) step = step * (0.01 / len);  // never jump across thin parts
        p -= step;
    }
    return p;
}

TriMesh marching_tetrahedra(const ScalarField& field, Vec3 lo, Vec3 hi, double cell) {
    const int nx = (int)std::ceil((hi.x - lo.x) / cell) + 1;
    const int ny = (int)std::ceil((hi.y - lo.y) / cell) + 1;
    const int nz = (int)std::ceil((hi.z - lo.z) / cell) + 1;
    auto idx = [&](int i, int j, int k) { return ((size_t)k * ny + j) * nx + i; };
    auto pos = [&](int i, int j, int k) { return Vec3{lo.x + i * cell, lo.y + j * cell, lo.z + k * cell}; };
    std::vector<float> val((size_t)nx * ny * nz);
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                double v = field(pos(i, j, k));
                if (std::fabs(v) < 1e-7) v = 1e-7;  // no grid point exactly on the surface
                val[idx(i, j, k)] = (float)v;
            }
    TriMesh m;
    std::unordered_map<uint64_t, uint32_t> edge_vertex;
    edge_vertex.reserve(1 << 20);
    const uint64_t total = (uint64_t)nx * ny * nz;
    auto grid_pos = [&](size_t g) {
        const int i = int(g % nx), j = int((g / nx) % ny), k = int(g / ((size_t)nx * ny));
        return pos(i, j, k);
    };
    auto vertex_on = [&](size_t a, size_t b) {
        if (a > b) std::swap(a, b);
        const uint64_t key = (uint64_t)a * total + b;
        auto it = edge_vertex.find(key);
        if (it != edge_vertex.end()) return it->second;
        const double va = val[a], vb = val[b];
        const double t = va / (va - vb);
        const uint32_t id = (uint32_t)m.positions.size();
        m.positions.push_back(lerp(grid_pos(a), grid_pos(b), t));
        edge_vertex.emplace(key, id);
        return id;
    };
    // Kuhn triangulation: 6 tetrahedra per cube along the (0,0,0)-(1,1,1) diagonal; neighbouring
    // cubes split shared faces the same way, so the extracted surface is watertight.
    static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    auto emit = [&](uint32_t a, uint32_t b, uint32_t c, const Vec3& out_dir) {
        const Vec3 n = cross(m.positions[b] - m.positions[a], m.positions[c] - m.positions[a]);
        if (dot(n, out_dir) < 0) std::swap(b, c);
        if (a != b && b != c && a != c) m.triangles.push_back({a, b, c});
    };
    for (int k = 0; k + 1 < nz; ++k)
        for (int j = 0; j + 1 < ny; ++j)
            for (int i = 0; i + 1 < nx; ++i) {
                bool any_in = false, any_out = false;
                for (int c = 0; c < 8; ++c) {
                    const float v = val[idx(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))];
                    (v < 0 ? any_in : any_out) = true;
                }
                if (!any_in || !any_out) continue;
                for (const auto& pm : perms) {
                    int c[3] = {0, 0, 0};
                    size_t g[4];
                    g[0] = idx(i, j, k);
                    for (int s = 0; s < 3; ++s) {
                        c[pm[s]] = 1;
                        g[s + 1] = idx(i + c[0], j + c[1], k + c[2]);
                    }
                    int in[4], out[4], ni = 0, no = 0;
                    for (int s = 0; s < 4; ++s) (val[g[s]] < 0 ? in[ni++] : out[no++]) = s;
                    if (ni == 0 || no == 0) continue;
                    Vec3 cin{0, 0, 0}, cout{0, 0, 0};
                    for (int s = 0; s < ni; ++s) cin += grid_pos(g[in[s]]);
                    for (int s = 0; s < no; ++s) cout += grid_pos(g[out[s]]);
                    const Vec3 dir = cout / double(no) - cin / double(ni);
                    if (ni == 1 || no == 1) {
                        const bool lone_in = ni == 1;
                        const int lone = lone_in ? in[0] : out[0];
                        const int* others = lone_in ? out : in;
                        emit(vertex_on(g[lone], g[others[0]]), vertex_on(g[lone], g[others[1]]),
                             vertex_on(g[lone], g[others[2]]), dir);
                    } else {
                        const uint32_t ac = vertex_on(g[in[0]], g[out[0]]), ad = vertex_on(g[in[0]], g[out[1]]);
                        const uint32_t bd = vertex_on(g[in[1]], g[out[1]]), bc = vertex_on(g[in[1]], g[out[0]]);
                        emit(ac, ad, bd, dir);
                        emit(ac, bd, bc, dir);
                    }
                }
            }
    keep_largest_component(m);
    compact(m);
    return m;
}

namespace {

class Remesher {
public:
    Remesher(TriMesh& m, const ScalarField& f, const ScalarField& sizing) : m_(m), field_(f), sizing_(sizing) {}

    void set_length(double l) { length_ = l; }
    double target(const Vec3& p) const { return length_ * (sizing_ ? sizing_(p) : 1.0); }

    void rebuild() {
        std::vector<Triangle> alive;
        alive.reserve(m_.triangles.size());
        for (size_t f = 0; f < m_.triangles.size(); ++f)
            if (!dead_.size() || !dead_[f]) alive.push_back(m_.triangles[f]);
        m_.triangles.swap(alive);
        dead_.assign(m_.triangles.size(), 0);
        const size_t nv = m_.positions.size();
        vf_off_.assign(nv + 1, 0);
        for (const Triangle& t : m_.triangles)
            for (uint32_t v : t) ++vf_off_[v + 1];
        for (size_t v = 0; v < nv; ++v) vf_off_[v + 1] += vf_off_[v];
        vf_.resize(vf_off_.back());
        std::vector<uint32_t> fill(vf_off_.begin(), vf_off_.end() - 1);
        for (size_t f = 0; f < m_.triangles.size(); ++f)
            for (uint32_t v : m_.triangles[f]) vf_[fill[v]++] = (uint32_t)f;
        struct Half {
            uint32_t a, b, f;
            bool operator<(const Half& o) const { return a != o.a ? a < o.a : (b != o.b ? b < o.b : f < o.f); }
        };
        std::vector<Half> hs;
        hs.reserve(m_.triangles.size() * 3);
        for (size_t f = 0; f < m_.triangles.size(); ++f)
            for (int i = 0; i < 3; ++i) {
                const uint32_t a = m_.triangles[f][i], b = m_.triangles[f][(i + 1) % 3];
                hs.push_back({std::min(a, b), std::max(a, b), (uint32_t)f});
            }
        std::sort(hs.begin(), hs.end());
        edges_.clear();
        for (size_t i = 0; i + 1 < hs.size(); ++i)
            if (hs[i].a == hs[i + 1].a && hs[i].b == hs[i + 1].b) {
                edges_.push_back({hs[i].a, hs[i].b, hs[i].f, hs[i + 1].f});
                ++i;
            }
        locked_.assign(nv, 0);
    }

    uint32_t opposite(uint32_t f, uint32_t a, uint32_t b) const {
        for (uint32_t v : m_.triangles[f])
            if (v != a && v != b) return v;
        return UINT32_MAX;
    }
    std::span<const uint32_t> faces_of(uint32_t v) const { return {vf_.data() + vf_off_[v], vf_.data() + vf_off_[v + 1]}; }
    void ring(uint32_t v, std::vector<uint32_t>& out) const {
        out.clear();
        for (uint32_t f : faces_of(v))
            for (uint32_t w : m_.triangles[f])
                if (w != v) out.push_back(w);
        std::sort(out.begin(), out.end());
        out.erase(std::unique(out.begin(), out.end()), out.end());
    }
    size_t valence(uint32_t v) const { return faces_of(v).size(); }  // closed manifold: faces = edges
    Vec3 face_normal(const Triangle& t) const {
        return cross(m_.positions[t[1]] - m_.positions[t[0]], m_.positions[t[2]] - m_.positions[t[0]]);
    }
    static double min_angle(const Vec3& a, const Vec3& b, const Vec3& c) {
        const Vec3 p[3] = {a, b, c};
        double best = M_PI;
        for (int i = 0; i < 3; ++i) {
            const Vec3 e1 = p[(i + 1) % 3] - p[i], e2 = p[(i + 2) % 3] - p[i];
            best = std::min(best, std::atan2(length(cross(e1, e2)), dot(e1, e2)));
        }
        return best;
    }

    // Rotates face f so that it reads (u, w, o) with u -> w being edge {a, b} in face order.
    void oriented(uint32_t f, uint32_t a, uint32_t b, uint32_t& u, uint32_t& w, uint32_t& o) const {
        const Triangle& t = m_.triangles[f];
        for (int i = 0; i < 3; ++i) {
            const uint32_t x = t[i], y = t[(i + 1) % 3];
            if ((x == a && y == b) || (x == b && y == a)) {
                u = x;
                w = y;
                o = t[(i + 2) % 3];
                return;
            }
        }
    }

    size_t split_long() {
        rebuild();
        std::vector<std::pair<double, size_t>> order;
        for (size_t e = 0; e < edges_.size(); ++e) {
            const Vec3& a = m_.positions[edges_[e].a];
            const Vec3& b = m_.positions[edges_[e].b];
            const double r = length(a - b) / target((a + b) * 0.5);
            if (r > 4.0 / 3.0) order.push_back({-r, e});
        }
        std::sort(order.begin(), order.end());
        size_t done = 0;
        for (const auto& [neg, e] : order) {
            const Edge& E = edges_[e];
            if (locked_[E.a] || locked_[E.b]) continue;
            const uint32_t m = (uint32_t)m_.positions.size();
            m_.positions.push_back(project_to_surface(field_, (m_.positions[E.a] + m_.positions[E.b]) * 0.5));
            locked_.push_back(1);
            for (uint32_t f : {E.f0, E.f1}) {
                uint32_t u = 0, w = 0, o = 0;
                oriented(f, E.a, E.b, u, w, o);
                m_.triangles[f] = {u, m, o};
                m_.triangles.push_back({m, w, o});
                dead_.push_back(0);
                locked_[o] = 1;
            }
            locked_[E.a] = locked_[E.b] = 1;
            ++done;
        }
        return done;
    }

    size_t collapse_short() {
        rebuild();
        std::vector<std::pair<double, size_t>> order;
        for (size_t e = 0; e < edges_.size(); ++e) {
            const Vec3& a = m_.positions[edges_[e].a];
            const Vec3& b = m_.positions[edges_[e].b];
            const double r = length(a - b) / target((a + b) * 0.5);
            if (r < 4.0 / 5.0) order.push_back({r, e});
        }
        std::sort(order.begin(), order.end());
        std::vector<uint32_t> ra, rb, common;
        size_t done = 0;
        for (const auto& [r, e] : order) {
            const Edge& E = edges_[e];
            const uint32_t a = E.a, b = E.b;
            const uint32_t c = opposite(E.f0, a, b), d = opposite(E.f1, a, b);
            if (locked_[a] || locked_[b] || locked_[c] || locked_[d]) continue;
            if (valence(c) <= 3 || valence(d) <= 3) continue;
            ring(a, ra);
            ring(b, rb);
            common.clear();
            std::set_intersection(ra.begin(), ra.end(), rb.begin(), rb.end(), std::back_inserter(common));
            if (common.size() != 2) continue;  // link condition
            if (ra.size() + rb.size() - 4 < 3) continue;
            const Vec3 np = project_to_surface(field_, (m_.positions[a] + m_.positions[b]) * 0.5);
            bool ok = true;
            for (const auto* rv : {&ra, &rb})
                for (uint32_t v : *rv)
                    if (v != a && v != b && length(m_.positions[v] - np) > 4.0 / 3.0 * target((m_.positions[v] + np) * 0.5))
                        ok = false;
            if (!ok) continue;
            for (uint32_t x : {a, b})
                for (uint32_t f : faces_of(x)) {
                    if (f == E.f0 || f == E.f1) continue;
                    Triangle t = m_.triangles[f];
                    const Vec3 before = face_normal(t);
                    Vec3 q[3];
                    for (int i = 0; i < 3; ++i) q[i] = (t[i] == a || t[i] == b) ? np : m_.positions[t[i]];
                    const Vec3 after = cross(q[1] - q[0], q[2] - q[0]);
                    if (dot(normalize(before), normalize(after)) < 0.5 || min_angle(q[0], q[1], q[2]) < 0.17) ok = false;
                }
            if (!ok) continue;
            m_.positions[b] = np;
            for (uint32_t f : faces_of(a)) {
                if (f == E.f0 || f == E.f1) {
                    dead_[f] = 1;
                    continue;
                }
                for (uint32_t& v : m_.triangles[f])
                    if (v == a) v = b;
            }
            // Faces around a and b are only ever changed by collapsing one of them, and c, d
            // lose faces: locking these four keeps every other vertex's face list valid.
            locked_[a] = locked_[b] = locked_[c] = locked_[d] = 1;
            ++done;
        }
        return done;
    }

    // Flips edges to bring valences towards 6 (mode 0) or to make the pair locally Delaunay (mode 1).
    size_t flip(int mode) {
        rebuild();
        size_t done = 0;
        for (const Edge& E : edges_) {
            const uint32_t a = E.a, b = E.b;
            const uint32_t c = opposite(E.f0, a, b), d = opposite(E.f1, a, b);
            if (locked_[a] || locked_[b] || locked_[c] || locked_[d]) continue;
            if (valence(a) <= 3 || valence(b) <= 3) continue;
            const Vec3 &pa = m_.positions[a], &pb = m_.positions[b], &pc = m_.positions[c], &pd = m_.positions[d];
            if (mode == 0) {
                auto dev = [](long v) { return (v - 6) * (v - 6); };
                const long va = (long)valence(a), vb = (long)valence(b), vc = (long)valence(c), vd = (long)valence(d);
                const long before = dev(va) + dev(vb) + dev(vc) + dev(vd);
                const long after = dev(va - 1) + dev(vb - 1) + dev(vc + 1) + dev(vd + 1);
                if (after >= before) continue;
            } else {
                auto angle = [](const Vec3& o, const Vec3& x, const Vec3& y) {
                    return std::atan2(length(cross(x - o, y - o)), dot(x - o, y - o));
                };
                if (angle(pc, pa, pb) + angle(pd, pa, pb) <= M_PI + 1e-3) continue;
            }
            // Edge c-d must not exist already.
            bool exists = false;
            for (uint32_t f : faces_of(c))
                for (uint32_t v : m_.triangles[f]) exists |= v == d;
            if (exists) continue;
            uint32_t u0 = 0, w0 = 0, o0 = 0;
            oriented(E.f0, a, b, u0, w0, o0);  // (u0, w0, c)
            const Triangle n0 = {o0, u0, d}, n1 = {d, w0, o0};
            const Vec3 old0 = normalize(face_normal(m_.triangles[E.f0])), old1 = normalize(face_normal(m_.triangles[E.f1]));
            const Vec3 nn0 = normalize(face_normal(n0)), nn1 = normalize(face_normal(n1));
            if (dot(old0, old1) < 0.8 || dot(nn0, nn1) < 0.8 || dot(nn0, old0 + old1) < 0 || dot(nn1, old0 + old1) < 0)
                continue;
            const double q_before = std::min(min_angle(pa, pb, pc), min_angle(pb, pa, pd));
            const double q_after = std::min(min_angle(m_.positions[n0[0]], m_.positions[n0[1]], m_.positions[n0[2]]),
                                            min_angle(m_.positions[n1[0]], m_.positions[n1[1]], m_.positions[n1[2]]));
            if (mode == 0 ? q_after < 0.5 * q_before : q_after <= q_before) continue;
            m_.triangles[E.f0] = n0;
            m_.triangles[E.f1] = n1;
            locked_[a] = locked_[b] = locked_[c] = locked_[d] = 1;
            ++done;
        }
        return done;
    }

    void relax(double lambda) {
        rebuild();
        const std::vector<Vec3> normals = vertex_normals(m_.positions, m_.triangles);
        std::vector<Vec3> next = m_.positions;
        // Vertices are independent here: two threads share the field evaluations.
        auto work = [&](uint32_t begin, uint32_t end) {
            for (uint32_t v = begin; v < end; ++v) {
                if (faces_of(v).empty()) continue;
                // Area-weighted centroid of the incident triangles' centroids (Botsch & Kobbelt).
                Vec3 c{0, 0, 0};
                double wsum = 0;
                for (uint32_t f : faces_of(v)) {
                    const Triangle& t = m_.triangles[f];
                    const Vec3 tc = (m_.positions[t[0]] + m_.positions[t[1]] + m_.positions[t[2]]) / 3.0;
                    const double s = target(tc);
                    const double w = 0.5 * length(face_normal(t)) / (s * s);
                    c += tc * w;
                    wsum += w;
                }
                if (wsum <= 0) continue;
                c = c / wsum;
                Vec3 d = c - m_.positions[v];
                d -= normals[v] * dot(normals[v], d);
                next[v] = project_to_surface(field_, m_.positions[v] + d * lambda);
            }
        };
        const uint32_t nv = (uint32_t)m_.positions.size();
        std::thread helper(work, nv / 2, nv);
        work(0, nv / 2);
        helper.join();
        // Accept a move only where no incident triangle folds over.
        for (uint32_t v = 0; v < m_.positions.size(); ++v) {
            bool ok = true;
            for (uint32_t f : faces_of(v)) {
                const Triangle& t = m_.triangles[f];
                Vec3 q[3];
                for (int i = 0; i < 3; ++i) q[i] = t[i] == v ? next[v] : m_.positions[t[i]];
                if (dot(normalize(cross(q[1] - q[0], q[2] - q[0])), normalize(face_normal(t))) < 0.3) ok = false;
            }
            if (ok) m_.positions[v] = next[v];
        }
    }

    size_t live_vertices() const {
        std::vector<uint8_t> used(m_.positions.size(), 0);
        for (size_t f = 0; f < m_.triangles.size(); ++f)
            if (dead_.size() <= f || !dead_[f])
                for (uint32_t v : m_.triangles[f]) used[v] = 1;
        size_t n = 0;
        for (uint8_t u : used) n += u;
        return n;
    }

private:
    struct Edge {
        uint32_t a, b, f0, f1;
    };
    TriMesh& m_;
    const ScalarField& field_;
    const ScalarField& sizing_;
    double length_ = 0.01;
    std::vector<uint8_t> dead_;
    std::vector<uint32_t> vf_off_, vf_;
    std::vector<Edge> edges_;
    std::vector<uint8_t> locked_;
};

}  // namespace

void isotropic_remesh(TriMesh& mesh, const ScalarField& field, const RemeshOptions& o) {
    Remesher r(mesh, field, o.sizing);
    // Initial edge length from the area: a closed mesh has about 2V faces of area (sqrt 3 / 4) L^2.
    double weighted_area = 0;
    for (const Triangle& t : mesh.triangles) {
        const Vec3 c = (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) / 3.0;
        const double s = o.sizing ? o.sizing(c) : 1.0;
        weighted_area += 0.5 * length(cross(mesh.positions[t[1]] - mesh.positions[t[0]], mesh.positions[t[2]] - mesh.positions[t[0]])) / (s * s);
    }
    double len = std::sqrt(weighted_area / (2.0 * double(o.target_vertices) * std::sqrt(3.0) / 4.0));
    // Coarsen first without relaxing: each collapse pass removes a bounded share of vertices.
    r.set_length(len);
    for (int it = 0; it < 40; ++it) {
        const size_t before = r.live_vertices();
        r.collapse_short();
        r.flip(0);
        if (r.live_vertices() > before * 0.99) break;
    }
    for (int it = 0; it < o.iterations; ++it) {
        r.set_length(len);
        r.split_long();
        r.collapse_short();
        r.flip(0);
        r.relax(0.5);
        const size_t n = r.live_vertices();
        if (it >= 1) len *= std::pow(double(n) / double(o.target_vertices), 0.5);
    }
    // Settle the count inside the tolerance, then polish angles.
    for (int it = 0; it < 20; ++it) {
        const size_t n = r.live_vertices();
        if (n + o.tolerance >= o.target_vertices && n <= o.target_vertices + o.tolerance) break;
        len *= std::pow(double(n) / double(o.target_vertices), 0.5);
        r.set_length(len);
        r.split_long();
        r.collapse_short();
        r.flip(0);
        r.relax(0.5);
    }
    for (int it = 0; it < 4; ++it) {
        r.flip(1);
        r.relax(0.3);
    }
    r.flip(1);
    r.rebuild();
    compact(mesh);
}

}  // namespace pneuma::baker::detail
