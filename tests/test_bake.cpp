// The bake (bake.hpp): fidelity to the Poisson reference on the template, semantics (volume,
// chest share, still extremities, smoothness) on every baked test character, determinism and
// safe writes, real characters from ../shared/data when present.
#include <doctest/doctest.h>

#include <array>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/poisson.hpp"
#include "gltf_validator.hpp"
#include "tool_support.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/preview.hpp"
#include "pneuma/pneuma.h"

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#include <stb/stb_image.h>
#pragma GCC diagnostic pop

using namespace pneuma::baker;
namespace fs = std::filesystem;

namespace {

// Tolerances the issue states (tests check them on every character).
constexpr double kVolumeTol = 0.03;       // |dV - v| <= 3% of max(|v|, 0.5 L)
constexpr double kChestTol = 0.03;        // |chest share - s|
constexpr double kExtremityMm = 0.5;      // hands, feet, head
// Non-rigid limb fit (transfer): template arm and leg vertices to the character's limb surface.
constexpr double kLimbFitP95Mm = 10.0, kLimbFitMaxMm = 30.0;
// Smoothness: no vertex differs from the mean of its (welded) neighbours by more than this share
// of the largest displacement, at v_max for s = 0 .. 1.
// Coarse meshes (under 5,000 vertices: CesiumMan's torso rings are 3-5 cm apart) get 20%.
constexpr double kRoughnessShare = 0.12, kRoughnessShareCoarse = 0.20;

std::vector<uint8_t> vertex_classes(const BreathingModelView& m) {
    std::vector<uint8_t> c(m.vertices.size() / 3, (uint8_t)BodyClass::Torso);
    for (size_t t = 0; t < m.triangles.size() / 3; ++t) {
        const BodyClass b = body_class_of_part(m.part_names[m.part[t]]);
        if (b != BodyClass::Torso)
            for (int k = 0; k < 3; ++k) c[m.triangles[t * 3 + k]] = (uint8_t)b;
    }
    return c;
}

void check_semantics(const BakeReport& r) {
    INFO(r.text());
    CHECK(r.max_volume_error <= kVolumeTol);
    CHECK(r.max_chest_share_error <= kChestTol);
    CHECK(r.max_extremity_motion_mm < kExtremityMm);
    CHECK(r.max_roughness_mm <= (r.vertex_count < 5000 ? kRoughnessShareCoarse : kRoughnessShare) * r.max_displacement_mm);
    CHECK(r.max_displacement_mm > 1.0);  // it does breathe
}

struct Loaded {
    AlignedBytes bytes;
    pn_baked b{};
};
void load(const std::vector<uint8_t>& pnb, Loaded& l) {
    l.bytes = AlignedBytes(pnb.data(), pnb.size());
    REQUIRE(pn_baked_load(l.bytes.data(), l.bytes.size(), &l.b) == PN_OK);
}

std::vector<float> runtime_delta(const pn_baked& b, float s, float v) {
    const uint32_t N = pn_baked_vertex_count(&b), M = pn_baked_basis_count(&b);
    std::vector<float> w(M + 1), d(size_t(N) * 3);
    pn_weights(&b, s, v, w.data(), M + 1);
    pn_eval_job job{};
    job.baked = &b, job.weights = w.data(), job.k = M, job.out = d.data(), job.out_stride = 12, job.out_count = N;
    REQUIRE(pn_evaluate(&job) == PN_OK);
    return d;
}

// OBJ text of a mesh, scaled (file units per metre) and optionally Z up, with an extra group.
std::string obj_text(const std::vector<float>& x, const std::vector<uint32_t>& tri, double units_per_m, bool z_up,
                     const std::vector<float>* x2 = nullptr, const std::vector<uint32_t>* tri2 = nullptr) {
    std::string s = "# test character\no body\n";
    char line[128];
    auto emit = [&](const std::vector<float>& p) {
        for (size_t v = 0; v < p.size() / 3; ++v) {
            double a = p[v * 3] * units_per_m, b = p[v * 3 + 1] * units_per_m, c = p[v * 3 + 2] * units_per_m;
            if (z_up) {  // file: x, -z(forward is -y), y up
                std::snprintf(line, sizeof line, "v %.7f %.7f %.7f\n", a, -c, b);
            } else {
                std::snprintf(line, sizeof line, "v %.7f %.7f %.7f\n", a, b, c);
            }
            s += line;
        }
    };
    emit(x);
    if (x2) emit(*x2);
    for (size_t t = 0; t < tri.size(); t += 3) {
        std::snprintf(line, sizeof line, "f %u %u %u\n", tri[t] + 1, tri[t + 1] + 1, tri[t + 2] + 1);
        s += line;
    }
    if (x2) {
        s += "o shirt\n";
        const uint32_t off = (uint32_t)(x.size() / 3);
        for (size_t t = 0; t < tri2->size(); t += 3) {
            std::snprintf(line, sizeof line, "f %u %u %u\n", (*tri2)[t] + off + 1, (*tri2)[t + 1] + off + 1, (*tri2)[t + 2] + off + 1);
            s += line;
        }
    }
    return s;
}

// An open shirt 12 mm outside the torso (stomach and chest triangles of `m`).
void make_shirt(const BreathingModelView& m, std::vector<float>& x, std::vector<uint32_t>& tri, std::vector<uint32_t>& src) {
    const Character c = character_from_vertices("tmp", m.vertices, m.triangles);
    std::vector<int> map(m.vertices.size() / 3, -1);
    for (size_t t = 0; t < m.triangles.size() / 3; ++t) {
        const std::string& p = m.part_names[m.part[t]];
        if (p != "stomach" && p != "chest") continue;
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = m.triangles[t * 3 + k];
            if (map[v] < 0) {
                map[v] = (int)(x.size() / 3);
                src.push_back(v);
                for (int q = 0; q < 3; ++q) x.push_back(m.vertices[v * 3 + q] + 0.012f * c.normals[v * 3 + q]);
            }
            tri.push_back((uint32_t)map[v]);
        }
    }
}

std::string tmp_path(const std::string& name) { return (fs::temp_directory_path() / ("pneuma_bake_test_" + name)).string(); }

std::vector<uint8_t> read_all(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace

TEST_CASE("bake: the synthetic model's G_m solve back to its fields U_m") {
    const BreathingModelView m = make_synthetic_model();
    REQUIRE(validate_model_view(m));
    DisplacementPoisson P;
    REQUIRE(P.init(m.vertices, m.triangles, m.anchor));
    for (uint32_t c = 0; c < m.basis_count; ++c) {
        std::vector<double> g(m.gradients[c].begin(), m.gradients[c].end()), u;
        P.solve(g.data(), u);
        double err = 0, mx = 0;
        for (size_t i = 0; i < u.size(); ++i) err = std::max(err, std::fabs(u[i] - m.displacement[c][i])), mx = std::max(mx, (double)std::fabs(m.displacement[c][i]));
        INFO("component " << c << " max |U| " << mx * 1e3 << " mm, error " << err * 1e3 << " mm");
        CHECK(err < 1e-6);
        CHECK(mx > 1e-3);
    }
}

TEST_CASE("bake: fidelity on the template: runtime output equals the Poisson solve within 0.1 mm") {
    const BreathingModelView m = make_synthetic_model();
    const Character c = character_from_vertices("template", m.vertices, m.triangles);
    BakeOptions o;
    o.calibrate = false;  // compare against the model's own weights
    BakeResult r;
    REQUIRE(bake_character(m, c, o, {}, r));
    CHECK(r.report.path == "exact");
    Loaded l;
    load(r.pnb, l);
    DisplacementPoisson P;
    REQUIRE(P.init(m.vertices, m.triangles, m.anchor));
    const size_t T = m.triangles.size() / 3;
    const uint32_t M = m.basis_count;
    double worst = 0;
    for (float s : {0.f, 0.2f, 0.5f, 0.8f, 1.f})
        for (float v : {-1.f, -0.3f, 0.f, 0.7f, 1.5f, 3.f}) {
            // Reference: one Poisson solve of sum_m w_m G_m with the asset's weights as the model
            // components' weights (its bases are combinations of the components).
            const uint32_t K = pn_baked_basis_count(&l.b);
            std::vector<float> w(K + 1);
            pn_weights(&l.b, s, v, w.data(), K + 1);
            std::vector<double> G(T * 9, 0.0), u;
            for (uint32_t i = 0; i < K; ++i)
                for (uint32_t c = 0; c < M; ++c)
                    for (size_t k = 0; k < T * 9; ++k) G[k] += (double)w[i] * r.basis_from_model[i][c] * m.gradients[c][k];
            P.solve(G.data(), u);
            const std::vector<float> d = runtime_delta(l.b, s, v);
            for (size_t k = 0; k < u.size(); ++k) worst = std::max(worst, std::fabs(u[k] - (double)d[k]));
        }
    MESSAGE("fidelity: max |runtime - Poisson| = " << worst * 1e3 << " mm (int16 bound " << r.report.max_quantization_error_m * 1e3
                                                   << " mm per basis at unit weight)");
    CHECK(worst < 1e-4);
}

TEST_CASE("bake: semantics on the template and on a shape-space body (exact path)") {
    const BreathingModelView m = make_synthetic_model();
    for (float scale : {1.f, 1.12f}) {
        SyntheticModelOptions so;
        so.torso_scale_x = scale;
        so.torso_scale_z = 2.f - scale;
        const BreathingModelView body = make_synthetic_model(so);
        REQUIRE(body.triangles == m.triangles);
        const Character c = character_from_vertices("body", body.vertices, body.triangles);
        BakeResult r;
        REQUIRE(bake_character(m, c, {}, {}, r));
        CHECK(r.report.path == "exact");
        check_semantics(r.report);
    }
}

namespace {
// The other-topology character of the transfer and limb-fit tests: 36 segments, torso 8% wider,
// arms 40 degrees down (A-pose) where the template has a T-pose.
SyntheticModelOptions a_pose_character_options() {
    SyntheticModelOptions so;
    so.segments = 36;
    so.torso_scale_x = 1.08f;
    so.arm_down_deg = 40.f;
    return so;
}
}  // namespace

TEST_CASE("bake: transfer onto another topology (cm, Z up, A-pose, with a shirt), through OBJ import") {
    const BreathingModelView m = make_synthetic_model();
    const BreathingModelView body = make_synthetic_model(a_pose_character_options());
    std::vector<float> sx;
    std::vector<uint32_t> st, ssrc;
    make_shirt(body, sx, st, ssrc);
    const std::string path = tmp_path("transfer.obj");
    REQUIRE(write_file_atomic(path, obj_text(body.vertices, body.triangles, 100.0, true, &sx, &st)));
    ImportOptions io;
    io.up = Axis::PosZ;
    io.forward = Axis::NegY;
    Character c;
    REQUIRE(import_character(path, io, c));
    const uint32_t NB = (uint32_t)(body.vertices.size() / 3);
    REQUIRE(c.vertex_count() == NB + sx.size() / 3);
    CHECK(std::fabs(c.positions[1] - body.vertices[1]) < 1e-4);  // units and axes normalised

    BakeResult r;
    REQUIRE(bake_character(m, c, {}, {}, r));
    CHECK(r.report.path == "transfer");
    CHECK(r.report.alignment == "shape");
    check_semantics(r.report);
    // Ground truth classes of the character (from its own generation): hands, feet, head still.
    const std::vector<uint8_t> cls = vertex_classes(body);
    Loaded l;
    load(r.pnb, l);
    double still = 0, shirt_gap = 0, body_max = 0;
    for (float s : {0.f, 0.5f, 1.f})
        for (float v : {-1.f, 3.f}) {
            const std::vector<float> d = runtime_delta(l.b, s, v);
            for (uint32_t i = 0; i < NB; ++i) {
                const double n = std::sqrt(d[i * 3] * d[i * 3] + d[i * 3 + 1] * d[i * 3 + 1] + d[i * 3 + 2] * d[i * 3 + 2]);
                if (cls[i] == (uint8_t)BodyClass::Hand || cls[i] == (uint8_t)BodyClass::Foot || cls[i] == (uint8_t)BodyClass::Head)
                    still = std::max(still, n);
                body_max = std::max(body_max, n);
            }
            // The shirt follows the torso beneath it: each shirt vertex against the body vertex
            // it was offset from.
            for (size_t i = 0; i < ssrc.size(); ++i) {
                double e = 0;
                for (int k = 0; k < 3; ++k) {
                    const double q = d[(NB + i) * 3 + k] - d[size_t(ssrc[i]) * 3 + k];
                    e += q * q;
                }
                shirt_gap = std::max(shirt_gap, std::sqrt(e));
            }
        }
    MESSAGE("transfer: max extremity motion " << still * 1e3 << " mm, max body motion " << body_max * 1e3 << " mm, fit rms "
                                              << r.report.fit_rms_mm << " mm");
    CHECK(still * 1e3 < kExtremityMm);
    CHECK(body_max > 5e-3);
    MESSAGE("shirt: max |shirt delta - body delta beneath| " << shirt_gap * 1e3 << " mm");
    CHECK(shirt_gap < 0.25 * body_max);
    // The shirt is an open part lying on the body: left out of the measurement (clothing), so
    // the volume and chest share are measured on the body itself.
    CHECK(r.report.measurement == "character");
    bool shirt_noted = false;
    for (const std::string& n : r.report.notes) shirt_noted |= n.find("clothing") != std::string::npos;
    CHECK(shirt_noted);

    // Without the shirt the character is closed: volume and chest share are calibrated and
    // measured on its own surface.
    REQUIRE(write_file_atomic(path, obj_text(body.vertices, body.triangles, 100.0, true)));
    Character closed;
    REQUIRE(import_character(path, io, closed));
    BakeResult rc;
    REQUIRE(bake_character(m, closed, {}, {}, rc));
    CHECK(rc.report.measurement == "character");
    check_semantics(rc.report);
    fs::remove(path);
}

namespace {
// Distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
double point_triangle_distance(const float* p, const float* a, const float* b, const float* c) {
    double ab[3], ac[3], ap[3];
    for (int k = 0; k < 3; ++k) ab[k] = b[k] - a[k], ac[k] = c[k] - a[k], ap[k] = p[k] - a[k];
    auto dot = [](const double* x, const double* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
    auto dist = [&](double u, double v) {  // to a + u ab + v ac
        double e = 0;
        for (int k = 0; k < 3; ++k) e += std::pow(a[k] + u * ab[k] + v * ac[k] - p[k], 2);
        return std::sqrt(e);
    };
    const double d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return dist(0, 0);
    double bp[3], cp[3];
    for (int k = 0; k < 3; ++k) bp[k] = p[k] - b[k], cp[k] = p[k] - c[k];
    const double d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return dist(1, 0);
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return dist(d1 / (d1 - d3), 0);
    const double d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return dist(0, 1);
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return dist(0, d2 / (d2 - d6));
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return dist(1 - w, w);
    }
    const double den = 1 / (va + vb + vc);
    return dist(vb * den, vc * den);
}
}  // namespace

TEST_CASE("bake: non-rigid limb fit: the fitted template's arms and legs lie on an A-pose character's") {
    // Template: T-pose arms. Character: other topology, arms 40 degrees down, wider torso.
    const BreathingModelView m = make_synthetic_model();
    const BreathingModelView body = make_synthetic_model(a_pose_character_options());
    const Character c = character_from_vertices("a-pose", body.vertices, body.triangles);
    const std::vector<uint8_t> tcls = vertex_classes(m);
    auto limb_distances = [&](const BakeResult& r, BodyClass which) {
        std::vector<uint32_t> tris;
        for (size_t t = 0; t < body.triangles.size() / 3; ++t)
            if (body_class_of_part(body.part_names[body.part[t]]) == which) tris.push_back((uint32_t)t);
        std::vector<double> d;
        for (size_t v = 0; v < tcls.size(); ++v) {
            if (tcls[v] != (uint8_t)which) continue;
            double best = INFINITY;
            for (uint32_t t : tris)
                best = std::min(best, point_triangle_distance(&r.fitted_template[v * 3], &body.vertices[body.triangles[t * 3] * 3],
                                                              &body.vertices[body.triangles[t * 3 + 1] * 3], &body.vertices[body.triangles[t * 3 + 2] * 3]));
            d.push_back(best * 1e3);
        }
        std::sort(d.begin(), d.end());
        return d;
    };
    BakeOptions off;  // global scaling only: no limb segments, no non-rigid fit
    off.fit_limbs = false;
    off.fit_iterations = 0;
    BakeResult r0, r1;
    REQUIRE(bake_character(m, c, off, {}, r0));
    REQUIRE(bake_character(m, c, {}, {}, r1));
    REQUIRE(r1.fitted_template.size() == m.vertices.size());
    for (BodyClass which : {BodyClass::Arm, BodyClass::Leg}) {
        const std::vector<double> d0 = limb_distances(r0, which), d1 = limb_distances(r1, which);
        REQUIRE(!d1.empty());
        const double p95_0 = d0[d0.size() * 95 / 100], p95_1 = d1[d1.size() * 95 / 100];
        MESSAGE(std::string(body_class_name(which)) << ": template vertices to the character's surface, 95th percentile " << p95_1 << " mm, max "
                                       << d1.back() << " mm (global scaling only: " << p95_0 << " mm, max " << d0.back() << " mm)");
        CHECK(p95_1 <= kLimbFitP95Mm);
        CHECK(d1.back() <= kLimbFitMaxMm);
        if (which == BodyClass::Arm) CHECK(p95_1 * 4 < p95_0);  // the arms were 40 degrees off
    }
    CHECK(r1.report.limb_fit_rms_mm > 0);
    CHECK(r1.report.limb_fit_rms_mm <= kLimbFitP95Mm);
    check_semantics(r1.report);
}

TEST_CASE("bake: deterministic bytes and safe writes") {
    const BreathingModelView m = make_synthetic_model();
    SyntheticModelOptions so;
    so.segments = 30;
    const BreathingModelView body = make_synthetic_model(so);
    const std::string obj = tmp_path("det.obj"), out = tmp_path("det.pnb"), glb = tmp_path("det.glb");
    REQUIRE(write_file_atomic(obj, obj_text(body.vertices, body.triangles, 1.0, false)));
    BakeOutputs outs;
    outs.pnb = out;
    outs.gltf = glb;
    outs.clip = {{0.f, 0.5f, 0.f}, {2.f, 0.5f, 1.f}, {4.f, 0.5f, 0.f}};
    BakeResult r1, r2;
    REQUIRE(bake_to_files(m, obj, {}, {}, outs, {}, r1));
    const std::vector<uint8_t> a = read_all(out), ga = read_all(glb);
    REQUIRE(bake_to_files(m, obj, {}, {}, outs, {}, r2));
    CHECK(a == read_all(out));
    CHECK(ga == read_all(glb));
    pneuma_test::check_gltf_valid({glb});
    CHECK(a == r1.pnb);
    CHECK(r1.report.json() == r2.report.json());
    // A failing bake (not a humanoid: a flat sheet) leaves the existing outputs untouched.
    const std::string bad = tmp_path("sheet.obj");
    REQUIRE(write_file_atomic(bad, std::string("v 0 0 0\nv 1 0 0\nv 0 0 1\nv 1 0 1\nf 1 2 3\nf 2 4 3\n")));
    BakeResult r3;
    const Status s = bake_to_files(m, bad, {}, {}, outs, {}, r3);
    CHECK(!s);
    MESSAGE("not humanoid: " << s.message());
    CHECK(s.message().find("sheet") != std::string::npos);
    CHECK(read_all(out) == a);
    CHECK(read_all(glb) == ga);
    fs::remove(obj), fs::remove(out), fs::remove(glb), fs::remove(bad);
}

TEST_CASE("bake: clear errors for unusable input") {
    const BreathingModelView m = make_synthetic_model();
    BakeResult r;
    // Exact path forced on another topology.
    SyntheticModelOptions so;
    so.segments = 30;
    const BreathingModelView body = make_synthetic_model(so);
    const Character c = character_from_vertices("other", body.vertices, body.triangles);
    BakeOptions o;
    o.path = BakePath::Exact;
    Status s = bake_character(m, c, o, {}, r);
    CHECK(!s);
    CHECK(s.message().find("topology") != std::string::npos);
    // A model with a broken field.
    BreathingModelView bad = m;
    bad.displacement[1].resize(5);
    s = bake_character(bad, c, {}, {}, r);
    CHECK(!s);
    CHECK(s.message().find("displacement[1]") != std::string::npos);
    // Files the importer refuses: no triangles, a point cloud of one point.
    for (auto [name, text] : {std::pair<const char*, const char*>{"points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"},
                              {"degenerate.obj", "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n"}}) {
        const std::string p = tmp_path(name);
        REQUIRE(write_file_atomic(p, std::string(text)));
        BakeOutputs outs;
        outs.pnb = tmp_path("never.pnb");
        BakeResult rr;
        const Status e = bake_to_files(m, p, {}, {}, outs, {}, rr);
        CHECK(!e);
        const std::string msg = std::string(name) + ": " + e.message();
        MESSAGE(msg);
        CHECK(e.message().find(name) != std::string::npos);
        CHECK(!fs::exists(outs.pnb));
        fs::remove(p);
    }
    // Cancelled through the progress callback.
    Progress p;
    p.fn = [](void*, float f, const char*) { return f < 0.3f; };
    s = bake_character(m, c, {}, p, r);
    CHECK(!s);
    CHECK(s.message().find("cancelled") != std::string::npos);
}

TEST_CASE("bake: preview deforms the character exactly as the runtime") {
    const BreathingModelView m = make_synthetic_model();
    const std::string obj = tmp_path("prev.obj"), pnb = tmp_path("prev.pnb"), outp = tmp_path("prev_posed.obj");
    REQUIRE(write_file_atomic(obj, obj_text(m.vertices, m.triangles, 1.0, false)));
    BakeOutputs outs;
    outs.pnb = pnb;
    BakeResult r;
    REQUIRE(bake_to_files(m, obj, {}, {}, outs, {}, r));
    PreviewOptions po;
    po.s = 0.3f, po.v = 2.f;
    REQUIRE(preview_to_file(pnb, obj, outp, po));
    Character posed, rest;
    REQUIRE(import_character(outp, {}, posed));
    REQUIRE(import_character(obj, {}, rest));
    REQUIRE(posed.vertex_count() == rest.vertex_count());
    Loaded l;
    load(r.pnb, l);
    const std::vector<float> d = runtime_delta(l.b, po.s, po.v);
    double err = 0, mx = 0;
    for (size_t i = 0; i < d.size(); ++i) {
        err = std::max(err, std::fabs((double)posed.positions[i] - rest.positions[i] - d[i]));
        mx = std::max(mx, (double)std::fabs(d[i]));
    }
    CHECK(mx > 1e-3);
    CHECK(err < 1e-6);
    fs::remove(obj), fs::remove(pnb), fs::remove(outp);
}

TEST_CASE("bake: real characters from ../shared/data (skipped when absent, a failure under CI=true)") {
    const fs::path data = fs::path(PNEUMA_TEST_DATA) / ".." / ".." / ".." / "shared" / "data";
    const fs::path root = data;
    if (!fs::exists(root / "characters")) return pneuma_test::skip("../shared/data is absent");
    const BreathingModelView m = make_synthetic_model();
    for (const char* name : {"characters/CesiumMan.glb", "characters/RiggedFigure.glb", "makehuman/3dobjs/base.obj"}) {
        const fs::path p = root / name;
        if (!fs::exists(p)) {
            pneuma_test::skip(p.string() + " is absent");
            continue;
        }
        Character c;
        REQUIRE(import_character(p.string(), {}, c));
        if (std::string(name).find("makehuman") != std::string::npos) {
            // The body proper (data/README.md): vertices 0-13379, group "body"; the rest are
            // helpers (tights, joint markers, eyes) that are not part of the skin surface.
            const CharacterPrimitive& prim = c.primitives.at(0);
            const CharacterPrimitive::Group* body = nullptr;
            for (const auto& g : prim.groups)
                if (g.name == "body") body = &g;
            REQUIRE(body);
            std::vector<uint32_t> tri(c.indices.begin() + body->first_index, c.indices.begin() + body->first_index + body->index_count);
            uint32_t nv = 0;
            for (uint32_t i : tri) nv = std::max(nv, i + 1);
            std::vector<float> x(c.positions.begin(), c.positions.begin() + size_t(nv) * 3);
            c = character_from_vertices(p.string() + " (body)", x, tri);
        }
        BakeResult r;
        const Status s = bake_character(m, c, {}, {}, r);
        const std::string msg = std::string(name) + ": " + s.message();
        INFO(msg);
        REQUIRE(s);
        MESSAGE(r.report.text());
        CHECK(r.report.path == "transfer");
        CHECK(r.report.measurement == "character");  // closed bodies
        bool coarse = false;
        for (const std::string& n : r.report.notes) coarse |= n.rfind("COARSE MESH", 0) == 0;
        // RiggedFigure's torso is a box of a few dozen vertices: the report says so, and only the
        // volume is held (within 5%: the asset's table interpolates between knots where 44
        // vertices carry all of the motion).
        CHECK(coarse == (std::string(name).find("RiggedFigure") != std::string::npos));
        if (coarse) CHECK(r.report.max_volume_error <= 0.05);
        else check_semantics(r.report);
    }
    // Not a humanoid: a skinned cylinder.
    const fs::path cyl = root / "characters/RiggedSimple.glb";
    if (!fs::exists(cyl)) pneuma_test::skip(cyl.string() + " is absent");
    if (fs::exists(cyl)) {
        Character c;
        REQUIRE(import_character(cyl.string(), {}, c));
        BakeResult r;
        const Status s = bake_character(m, c, {}, {}, r);
        CHECK(!s);
        MESSAGE("RiggedSimple: " << s.message());
    }
}

namespace {

// Where the glTF tests write their files (each is checked by the Khronos validator where it is
// written): a folder under the system temp directory, created if missing.
fs::path gltf_out_dir() {
    const fs::path dir = fs::temp_directory_path() / "pneuma_bake_test_gltf";
    fs::create_directories(dir);
    return dir;
}

// A GLB's JSON chunk and BIN chunk.
struct Glb {
    nlohmann::json json;
    std::vector<uint8_t> bin;
};
bool parse_glb(const std::vector<uint8_t>& b, Glb& g) {
    auto u32 = [&](size_t o) { uint32_t v; std::memcpy(&v, &b[o], 4); return v; };
    if (b.size() < 20 || u32(0) != 0x46546C67u || u32(4) != 2 || u32(8) != b.size()) return false;
    const uint32_t jl = u32(12);
    if (u32(16) != 0x4E4F534Au || 20 + jl > b.size()) return false;
    g.json = nlohmann::json::parse(b.begin() + 20, b.begin() + 20 + jl);
    const size_t bo = 20 + jl;
    if (bo + 8 <= b.size() && u32(bo + 4) == 0x004E4942u) g.bin.assign(b.begin() + bo + 8, b.begin() + bo + 8 + u32(bo));
    return true;
}
std::vector<float> accessor_floats(const Glb& g, int a) {
    const auto& acc = g.json["accessors"][a];
    const auto& bv = g.json["bufferViews"][acc["bufferView"].get<int>()];
    const size_t comps = acc["type"] == "SCALAR" ? 1 : acc["type"] == "VEC2" ? 2 : acc["type"] == "VEC3" ? 3 : acc["type"] == "VEC4" ? 4 : 16;
    const size_t n = acc["count"].get<size_t>() * comps;
    const size_t off = bv.value("byteOffset", 0) + acc.value("byteOffset", 0);
    std::vector<float> out(n);
    std::memcpy(out.data(), g.bin.data() + off, n * 4);
    return out;
}

}  // namespace

TEST_CASE("bake: glTF output with morph targets and a breathing animation") {
    const BreathingModelView m = make_synthetic_model();
    const fs::path dir = gltf_out_dir();
    const std::string obj = (dir / "template.obj").string();
    REQUIRE(write_file_atomic(obj, obj_text(m.vertices, m.triangles, 1.0, false)));
    std::vector<BreathSample> clip;
    for (int i = 0; i <= 40; ++i) clip.push_back({0.1f * i, 0.5f + 0.4f * std::sin(0.3f * i), 1.5f - 1.5f * std::cos(0.6f * i)});

    SUBCASE("bases, GLB") {
        BakeOutputs outs;
        outs.pnb = (dir / "template.pnb").string();
        outs.gltf = (dir / "template_breathing.glb").string();
        outs.clip = clip;
        BakeResult r;
        REQUIRE(bake_to_files(m, obj, {}, {}, outs, {}, r));
        pneuma_test::check_gltf_valid({outs.gltf});
        Glb g;
        REQUIRE(parse_glb(read_all(outs.gltf), g));
        const auto& prim = g.json["meshes"][0]["primitives"][0];
        REQUIRE(prim["targets"].size() == m.basis_count);
        CHECK(g.json["meshes"][0]["weights"].size() == m.basis_count);
        REQUIRE(g.json["animations"].size() == 1);  // an OBJ has no animations of its own
        const auto& an = g.json["animations"][0];
        CHECK(an["name"] == "breathing");
        CHECK(an["channels"][0]["target"]["path"] == "weights");
        const std::vector<float> times = accessor_floats(g, an["samplers"][0]["input"].get<int>());
        const std::vector<float> w = accessor_floats(g, an["samplers"][0]["output"].get<int>());
        REQUIRE(times.size() == clip.size());
        REQUIRE(w.size() == clip.size() * m.basis_count);
        // Positions + sum_m w_m target_m at frame 7 equal the runtime's output there.
        Loaded l;
        load(r.pnb, l);
        const std::vector<float> ref = runtime_delta(l.b, clip[7].s, clip[7].v);
        const std::vector<float> pos = accessor_floats(g, prim["attributes"]["POSITION"].get<int>());
        std::vector<float> x = pos;
        for (uint32_t t = 0; t < m.basis_count; ++t) {
            const std::vector<float> d = accessor_floats(g, prim["targets"][t]["POSITION"].get<int>());
            for (size_t i = 0; i < x.size(); ++i) x[i] += w[7 * m.basis_count + t] * d[i];
        }
        double err = 0;
        for (size_t i = 0; i < x.size(); ++i) err = std::max(err, std::fabs((double)x[i] - m.vertices[i] - ref[i]));
        CHECK(err < 1e-6);
        // And it imports back as the same character.
        Character back;
        REQUIRE(import_character(outs.gltf, {}, back));
        REQUIRE(back.vertex_count() == m.vertices.size() / 3);
        for (size_t i = 0; i < back.positions.size(); ++i) REQUIRE(std::fabs(back.positions[i] - m.vertices[i]) < 1e-6);
    }
    SUBCASE("Draco compressed GLB: attributes decode in the original vertex order, targets stay plain") {
        BakeOutputs outs;
        outs.pnb = (dir / "template_draco.pnb").string();
        outs.gltf = (dir / "template_draco.glb").string();
        outs.gltf_options.draco = true;
        outs.clip = clip;
        BakeResult r;
        REQUIRE(bake_to_files(m, obj, {}, {}, outs, {}, r));
        pneuma_test::check_gltf_valid({outs.gltf});  // the validator cannot look inside the Draco data
        Glb g;
        REQUIRE(parse_glb(read_all(outs.gltf), g));
        const auto& prim = g.json["meshes"][0]["primitives"][0];
        CHECK(prim["extensions"].contains("KHR_draco_mesh_compression"));
        CHECK(!g.json["accessors"][prim["attributes"]["POSITION"].get<int>()].contains("bufferView"));
        REQUIRE(prim["targets"].size() == m.basis_count);
        const std::vector<float> d0 = accessor_floats(g, prim["targets"][0]["POSITION"].get<int>());
        MESSAGE("GLB with Draco: " << read_all(outs.gltf).size() << " bytes (morph targets stay uncompressed)");
        // Our importer decodes it: same vertices in the same order, within 16-bit quantization.
        Character back;
        REQUIRE(import_character(outs.gltf, {}, back));
        REQUIRE(back.vertex_count() == m.vertices.size() / 3);
        double err = 0;
        for (size_t i = 0; i < back.positions.size(); ++i) err = std::max(err, (double)std::fabs(back.positions[i] - m.vertices[i]));
        MESSAGE("Draco round trip: max position error " << err * 1e3 << " mm");
        CHECK(err < 1e-4);
        CHECK(back.indices == m.triangles);
        // The first target is the runtime's first basis, vertex for vertex.
        Loaded l;
        load(r.pnb, l);
        std::vector<float> w(m.basis_count + 1, 0.f), one(m.vertices.size());
        w[0] = 1.f;
        pn_eval_job job{};
        job.baked = &l.b, job.weights = w.data(), job.k = 1, job.out = one.data(), job.out_stride = 12, job.out_count = (uint32_t)(one.size() / 3);
        REQUIRE(pn_evaluate(&job) == PN_OK);
        REQUIRE(d0.size() == one.size());
        double terr = 0;
        for (size_t i = 0; i < d0.size(); ++i) terr = std::max(terr, (double)std::fabs(d0[i] - one[i]));
        CHECK(terr < 1e-7);
    }
    SUBCASE("collapsed for a fixed s, .gltf") {
        BakeOutputs outs;
        outs.pnb = (dir / "template_linear.pnb").string();
        outs.gltf = (dir / "template_collapsed.gltf").string();
        outs.morph.mode = MorphMode::Collapsed;
        outs.morph.s = 0.3f;
        outs.clip = clip;
        BakeOptions o;
        o.table = TableChoice::LinearV;
        BakeResult r;
        REQUIRE(bake_to_files(m, obj, {}, o, outs, {}, r));
        pneuma_test::check_gltf_valid({outs.gltf});
        CHECK(r.report.table == "cubic_s_linear_v");
        const std::vector<uint8_t> text = read_all(outs.gltf);
        const auto j = nlohmann::json::parse(text.begin(), text.end());
        CHECK(j["meshes"][0]["primitives"][0]["targets"].size() == 2);
        CHECK(j["meshes"][0]["extras"]["targetNames"][1] == "breath_per_litre");
        CHECK(r.report.collapse_error_mm < 1e-3);  // exact up to float rounding
        // A bicubic table collapses to its least-squares line over v; the report names the error.
        BakeOptions ob;
        ob.table = TableChoice::Bicubic;
        outs.pnb = (dir / "template_bicubic.pnb").string();
        outs.gltf = (dir / "template_collapsed_bicubic.gltf").string();
        REQUIRE(bake_to_files(m, obj, {}, ob, outs, {}, r));
        pneuma_test::check_gltf_valid({outs.gltf});
        CHECK(r.report.table == "bicubic");
        const std::vector<uint8_t> text2 = read_all(outs.gltf);
        const auto j2 = nlohmann::json::parse(text2.begin(), text2.end());
        CHECK(j2["meshes"][0]["primitives"][0]["targets"].size() == 2);
        bool noted = false;
        for (const std::string& n : r.report.notes) noted = noted || n.find("collapsed morph targets at s = 0.30") != std::string::npos;
        CHECK(noted);
    }
    SUBCASE("a skinned real character keeps its hierarchy and skin (skipped without ../shared/data, a failure under CI=true)") {
        const fs::path src = fs::path(PNEUMA_TEST_DATA) / ".." / ".." / ".." / "shared" / "data" / "characters" / "CesiumMan.glb";
        if (!fs::exists(src)) return pneuma_test::skip(src.string() + " is absent");
        BakeOutputs outs;
        outs.pnb = (dir / "cesium.pnb").string();
        outs.gltf = (dir / "cesium_breathing.glb").string();
        outs.clip = clip;
        BakeResult r;
        REQUIRE(bake_to_files(m, src.string(), {}, {}, outs, {}, r));
        Glb g;
        REQUIRE(parse_glb(read_all(outs.gltf), g));
        CHECK(g.json["skins"].size() == 1);
        Character a, b;
        REQUIRE(import_character(src.string(), {}, a));
        REQUIRE(import_character(outs.gltf, {}, b));
        REQUIRE(a.vertex_count() == b.vertex_count());
        double err = 0;
        for (size_t i = 0; i < a.positions.size(); ++i) err = std::max(err, (double)std::fabs(a.positions[i] - b.positions[i]));
        CHECK(err < 1e-5);
        // The preview writes the posed character as GLB too.
        PreviewOptions po;
        po.v = 2.f;
        REQUIRE(preview_to_file(outs.pnb, src.string(), (dir / "cesium_preview.glb").string(), po));
        pneuma_test::check_gltf_valid({outs.gltf, (dir / "cesium_preview.glb").string()});
    }
}

namespace {
std::string base64(const std::vector<uint8_t>& b) {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string o;
    for (size_t i = 0; i < b.size(); i += 3) {
        const uint32_t n = (uint32_t)b[i] << 16 | (i + 1 < b.size() ? (uint32_t)b[i + 1] << 8 : 0u) | (i + 2 < b.size() ? b[i + 2] : 0u);
        o += k[n >> 18 & 63], o += k[n >> 12 & 63];
        o += i + 1 < b.size() ? k[n >> 6 & 63] : '=';
        o += i + 2 < b.size() ? k[n & 63] : '=';
    }
    return o;
}
}  // namespace

TEST_CASE("bake: glTF output carries the character's materials, textures, samplers, images and texcoords") {
    const BreathingModelView m = make_synthetic_model();
    const fs::path dir = gltf_out_dir();
    // A textured .gltf character: one image as a data URI, one in a bufferView, two textures, a sampler.
    const size_t V = m.vertices.size() / 3;
    std::vector<float> uv(V * 2);
    for (size_t i = 0; i < V; ++i) uv[i * 2] = 0.5f + m.vertices[i * 3], uv[i * 2 + 1] = 1.f - m.vertices[i * 3 + 1] / 1.8f;
    Image red(4, 2, {0.9f, 0.2f, 0.1f}), blue(2, 2, {0.5f, 0.5f, 1.f});
    const std::vector<uint8_t> png0 = encode_png(red), png1 = encode_png(blue);
    std::vector<uint8_t> bin;
    auto put = [&](const void* p, size_t n) {
        const size_t off = bin.size();
        bin.insert(bin.end(), (const uint8_t*)p, (const uint8_t*)p + n);
        while (bin.size() % 4) bin.push_back(0);
        return off;
    };
    const size_t o_pos = put(m.vertices.data(), m.vertices.size() * 4), o_uv = put(uv.data(), uv.size() * 4),
                 o_idx = put(m.triangles.data(), m.triangles.size() * 4), o_png = put(png1.data(), png1.size());
    float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
    for (size_t i = 0; i < V; ++i)
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], m.vertices[i * 3 + k]), hi[k] = std::max(hi[k], m.vertices[i * 3 + k]);
    nlohmann::json g = {
        {"asset", {{"version", "2.0"}}},
        {"scene", 0},
        {"scenes", {{{"nodes", {0}}}}},
        {"nodes", {{{"name", "Body"}, {"mesh", 0}}}},
        {"meshes", {{{"name", "body"}, {"primitives", {{{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 1}}}, {"indices", 2}, {"material", 0}}}}}}},
        {"materials", {{{"name", "Skin"}, {"doubleSided", true},
                        {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"baseColorFactor", {0.9, 0.8, 0.7, 1.0}}, {"metallicFactor", 0.0}}},
                        {"normalTexture", {{"index", 1}, {"scale", 0.5}}}}}},
        {"textures", {{{"sampler", 0}, {"source", 0}}, {{"source", 1}}}},
        {"samplers", {{{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 33648}}}},
        {"images", {{{"name", "albedo"}, {"uri", "data:image/png;base64," + base64(png0)}}, {{"name", "normals"}, {"bufferView", 3}, {"mimeType", "image/png"}}}},
        {"accessors", {{{"bufferView", 0}, {"componentType", 5126}, {"count", V}, {"type", "VEC3"}, {"min", {lo[0], lo[1], lo[2]}}, {"max", {hi[0], hi[1], hi[2]}}},
                       {{"bufferView", 1}, {"componentType", 5126}, {"count", V}, {"type", "VEC2"}},
                       {{"bufferView", 2}, {"componentType", 5125}, {"count", m.triangles.size()}, {"type", "SCALAR"}}}},
        {"bufferViews", {{{"buffer", 0}, {"byteOffset", o_pos}, {"byteLength", m.vertices.size() * 4}, {"target", 34962}},
                         {{"buffer", 0}, {"byteOffset", o_uv}, {"byteLength", uv.size() * 4}, {"target", 34962}},
                         {{"buffer", 0}, {"byteOffset", o_idx}, {"byteLength", m.triangles.size() * 4}, {"target", 34963}},
                         {{"buffer", 0}, {"byteOffset", o_png}, {"byteLength", png1.size()}}}},
        {"buffers", {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(bin)}}}}};
    const std::string src = (dir / "textured_source.gltf").string();
    REQUIRE(write_file_atomic(src, g.dump()));
    for (const char* name : {"textured_breathing.glb", "textured_breathing_draco.glb"}) {
        CAPTURE(name);
        BakeOutputs outs;
        outs.pnb = (dir / "textured.pnb").string();
        outs.gltf = (dir / name).string();
        outs.gltf_options.draco = std::string(name).find("draco") != std::string::npos;
        BakeResult r;
        REQUIRE(bake_to_files(m, src, {}, {}, outs, {}, r));
        pneuma_test::check_gltf_valid({outs.gltf});
        Glb out;
        REQUIRE(parse_glb(read_all(outs.gltf), out));
        const auto& j = out.json;
        REQUIRE(j["materials"].size() == 1);
        CHECK(j["materials"][0]["name"] == "Skin");
        CHECK(j["materials"][0]["doubleSided"] == true);
        CHECK(j["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"][1].get<double>() == doctest::Approx(0.8));
        CHECK(j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"] == 0);
        CHECK(j["materials"][0]["normalTexture"]["index"] == 1);
        CHECK(j["materials"][0]["normalTexture"]["scale"].get<double>() == doctest::Approx(0.5));
        REQUIRE(j["textures"].size() == 2);
        CHECK(j["textures"][0]["sampler"] == 0);
        CHECK(j["textures"][1]["source"] == 1);
        REQUIRE(j["samplers"].size() == 1);
        CHECK(j["samplers"][0]["minFilter"] == 9987);
        CHECK(j["samplers"][0]["wrapS"] == 33648);
        REQUIRE(j["images"].size() == 2);
        CHECK(j["images"][0]["name"] == "albedo");
        for (int i = 0; i < 2; ++i) {
            const auto& im = j["images"][i];
            CHECK(!im.contains("uri"));
            CHECK(im["mimeType"] == "image/png");
            const auto& bv = j["bufferViews"][im["bufferView"].get<int>()];
            const size_t off = bv.value("byteOffset", 0), len = bv["byteLength"].get<size_t>();
            REQUIRE(off + len <= out.bin.size());
            const std::vector<uint8_t> bytes(out.bin.begin() + off, out.bin.begin() + off + len);
            CHECK(bytes == (i == 0 ? png0 : png1));  // carried byte for byte, never decoded
        }
        const auto& prim = j["meshes"][0]["primitives"][0];
        CHECK(prim["material"] == 0);
        REQUIRE(prim["attributes"].contains("TEXCOORD_0"));
        // Texcoords come back as given (within 12-bit quantization in the Draco file).
        Character back;
        REQUIRE(import_character(outs.gltf, {}, back));
        REQUIRE(back.texcoords.size() == uv.size());
        double err = 0;
        for (size_t i = 0; i < uv.size(); ++i) err = std::max(err, (double)std::fabs(back.texcoords[i] - uv[i]));
        CHECK(err < (outs.gltf_options.draco ? 1e-3 : 1e-7));
        REQUIRE(back.gltf_materials != nullptr);
    }
    // An external image file next to the source is read and embedded; a missing one keeps its
    // uri (with a warning); that output is not validated (the validator cannot resolve the uri).
    const std::string ext_png = (dir / "textured_albedo.png").string();
    REQUIRE(write_file_atomic(ext_png, png0));
    g["images"][0] = {{"name", "albedo"}, {"uri", "textured_albedo.png"}};
    const std::string src2 = (dir / "textured_external.gltf").string();
    REQUIRE(write_file_atomic(src2, g.dump()));
    BakeOutputs outs;
    outs.pnb = (dir / "textured.pnb").string();
    outs.gltf = (dir / "textured_external_breathing.glb").string();
    BakeResult r;
    REQUIRE(bake_to_files(m, src2, {}, {}, outs, {}, r));
    pneuma_test::check_gltf_valid({outs.gltf});
    Glb out;
    REQUIRE(parse_glb(read_all(outs.gltf), out));
    const auto& im0 = out.json["images"][0];
    CHECK(!im0.contains("uri"));
    CHECK(im0["mimeType"] == "image/png");
    const auto& bv0 = out.json["bufferViews"][im0["bufferView"].get<int>()];
    const size_t off0 = bv0.value("byteOffset", 0);
    CHECK(std::vector<uint8_t>(out.bin.begin() + off0, out.bin.begin() + off0 + bv0["byteLength"].get<size_t>()) == png0);
    fs::remove(ext_png);
    Character missing;
    REQUIRE(import_character(src2, {}, missing));
    bool warned = false;
    for (const std::string& w : missing.warnings) warned = warned || w.find("textured_albedo.png' could not be read") != std::string::npos;
    CHECK(warned);
    outs.gltf = tmp_path("textured_missing_image.glb");
    REQUIRE(bake_to_files(m, src2, {}, {}, outs, {}, r));
    REQUIRE(parse_glb(read_all(outs.gltf), out));
    CHECK(out.json["images"][0]["uri"] == "textured_albedo.png");
    for (const std::string& f : {src, src2, outs.gltf, (dir / "textured.pnb").string()}) fs::remove(f);
}

TEST_CASE("bake: report heat maps come from the synth renderer, the legend's top label is the reported maximum") {
    const BreathingModelView m = make_synthetic_model();
    SyntheticModelOptions so;
    so.segments = 30;
    const BreathingModelView body = make_synthetic_model(so);
    const std::string obj = tmp_path("heat.obj"), rep = tmp_path("heat_report");
    REQUIRE(write_file_atomic(obj, obj_text(body.vertices, body.triangles, 1.0, false)));
    BakeOutputs outs;
    outs.pnb = tmp_path("heat.pnb");
    outs.report_json = rep + ".json", outs.heatmap_prefix = rep;
    BakeResult r;
    REQUIRE(bake_to_files(m, obj, {}, {}, outs, {}, r));
    const std::vector<uint8_t> js = read_all(rep + ".json");
    const auto j = nlohmann::json::parse(js.begin(), js.end());
    const double max_mm = j["heatmaps"]["max_mm"].get<double>(), v_l = j["heatmaps"]["v_l"].get<double>();
    CHECK(v_l == doctest::Approx(3.0));
    // One scale for both pictures: the largest displacement at maximum inhale, which the report's
    // maximum over s at v = 3 L (same asset, same evaluation) covers.
    CHECK(max_mm > 1.0);
    CHECK(max_mm <= j["fidelity"]["max_displacement_mm"].get<double>() + 1e-3);
    Character c;
    REQUIRE(import_character(obj, {}, c));
    Loaded l;
    load(r.pnb, l);
    float smin, smax, vmin, vmax;
    pn_baked_ranges(&l.b, &smin, &smax, &vmin, &vmax);
    for (const char* kind : {"_chest.png", "_stomach.png"}) {
        CAPTURE(kind);
        const std::vector<uint8_t> png = read_all(rep + kind);
        int w = 0, h = 0, comp = 0;
        unsigned char* px = stbi_load_from_memory(png.data(), (int)png.size(), &w, &h, &comp, 3);
        REQUIRE(px != nullptr);
        const std::vector<uint8_t> img(px, px + size_t(w) * h * 3);
        stbi_image_free(px);
        // The layout of the synth renderer's picture of this character at this breath.
        const std::vector<float> d = runtime_delta(l.b, kind[1] == 'c' ? smax : smin, vmax);
        BodyViewsLayout lay;
        (void)heatmap_image(c, d, (float)max_mm, "", 640, &lay);
        CHECK(w == lay.width);
        CHECK(h == 640);
        CHECK(lay.legend_w > 0);
        CHECK(lay.max_mm == doctest::Approx(max_mm));
        auto at = [&](const std::vector<uint8_t>& im, int x, int y) { return &im[(size_t(y) * w + x) * 3]; };
        // The bar runs from red (top, max) to blue (bottom, 0 mm).
        const Rgb top = heat_color(1.0), bottom = heat_color(0.0);
        const uint8_t* pt = at(img, lay.legend_x + lay.legend_w / 2, lay.legend_y);
        const uint8_t* pb = at(img, lay.legend_x + lay.legend_w / 2, lay.legend_y + lay.legend_h - 1);
        CHECK(std::abs(pt[0] - std::lround(top.r * 255)) <= 1);
        CHECK(std::abs(pt[2] - std::lround(top.b * 255)) <= 1);
        CHECK(std::abs(pb[0] - std::lround(bottom.r * 255)) <= 1);
        CHECK(std::abs(pb[2] - std::lround(bottom.b * 255)) <= 1);
        // The top label's pixels are exactly the text of the reported maximum, and not of another value.
        const std::vector<std::string> labels = legend_labels(max_mm);
        char expect[32];
        std::snprintf(expect, sizeof expect, max_mm < 10 ? "%.1f mm" : "%.0f mm", max_mm);
        CHECK(labels.back() == expect);
        auto strip_matches = [&](const std::string& label) {
            Image ref(w, h, {1, 1, 1});
            draw_text(ref, lay.legend_x + lay.legend_w + 10, lay.legend_y - 6, label, {0.15f, 0.15f, 0.15f}, 2);
            for (int y = lay.legend_y - 6; y < lay.legend_y + 10; ++y)
                for (int x = lay.legend_x + lay.legend_w + 8; x < w; ++x)
                    if (std::memcmp(at(img, x, y), at(ref.rgb, x, y), 3) != 0) return false;
            return true;
        };
        CHECK(strip_matches(labels.back()));
        CHECK(!strip_matches(legend_labels(max_mm + 1.0).back()));
        fs::remove(rep + kind);
    }
    for (const std::string& f : {obj, outs.pnb, outs.report_json}) fs::remove(f);
}

TEST_CASE("bake: collapse of a bicubic bake (A + v B) stays within the reported collapse error") {
    const BreathingModelView m = make_synthetic_model();
    const Character c = character_from_vertices("template", m.vertices, m.triangles);
    BakeOptions o;
    o.table = TableChoice::Bicubic;
    BakeResult r;
    REQUIRE(bake_character(m, c, o, {}, r));
    REQUIRE(r.report.table == "bicubic");
    Loaded l;
    load(r.pnb, l);
    const uint32_t M = pn_baked_basis_count(&l.b), A = pn_baked_affected_count(&l.b);
    float smin, smax, vmin, vmax;
    pn_baked_ranges(&l.b, &smin, &smax, &vmin, &vmax);
    std::vector<float> ca(size_t(A) * 3), cb(ca.size()), d(ca.size()), w(M);
    double worst = 0, peak = 0;
    for (float s : {0.f, 0.25f, 0.5f, 0.75f, 1.f}) {
        REQUIRE(pn_collapse(&l.b, s, M, ca.data(), cb.data(), A) == PN_OK);
        for (int i = 0; i < 23; ++i) {  // v off the report's grid of 65
            const float v = vmin + (vmax - vmin) * (0.013f + 0.974f * i / 22.f);
            pn_weights(&l.b, s, v, w.data(), M);
            REQUIRE(pn_evaluate_sparse(&l.b, w.data(), M, 0, d.data(), 12, A) == PN_OK);
            for (uint32_t x = 0; x < A; ++x) {
                double e2 = 0, d2 = 0;
                for (int k = 0; k < 3; ++k) {
                    const double e = d[x * 3 + k] - (ca[x * 3 + k] + (double)v * cb[x * 3 + k]);
                    e2 += e * e, d2 += (double)d[x * 3 + k] * d[x * 3 + k];
                }
                worst = std::max(worst, std::sqrt(e2) * 1e3), peak = std::max(peak, std::sqrt(d2) * 1e3);
            }
        }
    }
    MESSAGE("bicubic collapse: reported " << r.report.collapse_error_mm << " mm, measured " << worst << " mm off the grid, of "
                                          << peak << " mm of motion");
    CHECK(r.report.collapse_error_mm > 0);
    CHECK(worst <= r.report.collapse_error_mm * 1.02 + 1e-4);
    CHECK(r.report.collapse_error_mm < 0.25 * peak);  // a line through the breath, not noise
    const std::string json = r.report.json();
    CHECK(json.find("\"collapse_error_mm\"") != std::string::npos);
    CHECK(r.report.text().find("collapse (pn_collapse, A + v B): max error") != std::string::npos);
}

#include "skinned_character.hpp"

using pneuma_test::skinned_glb;

TEST_CASE("bake: skinned character with Mixamo names: skeleton alignment and the breathing pose on its joints") {
    const BreathingModelView m = make_synthetic_model();
    SyntheticModelOptions so;
    so.segments = 30;
    const BreathingModelView body = make_synthetic_model(so);
    const std::string path = tmp_path("mixamo.glb");
    REQUIRE(write_file_atomic(path, skinned_glb(body, "mixamorig:", nullptr)));
    Character c;
    REQUIRE(import_character(path, {}, c));
    double err = 0;
    for (size_t i = 0; i < c.positions.size(); ++i) err = std::max(err, (double)std::fabs(c.positions[i] - body.vertices[i]));
    CHECK(err < 1e-5);  // bind pose: skinning is the identity
    BakeResult r;
    REQUIRE(bake_character(m, c, {}, {}, r));
    CHECK(r.report.alignment == "skeleton");
    CHECK(r.report.joint_convention == "mixamo");
    check_semantics(r.report);
    Loaded l;
    load(r.pnb, l);
    REQUIRE(pn_baked_joint_count(&l.b) == 5);
    const int32_t chest = pn_baked_find_joint(&l.b, "mixamorig:Spine2");
    const int32_t spine = pn_baked_find_joint(&l.b, "mixamorig:Spine");
    const int32_t arm = pn_baked_find_joint(&l.b, "mixamorig:LeftArm");
    REQUIRE(chest >= 0);
    REQUIRE(spine >= 0);
    REQUIRE(arm >= 0);
    std::vector<float> q(4 * 5);
    REQUIRE(pn_pose(&l.b, 0.5f, 2.f, 0.f, 1.f, q.data(), 5) == PN_OK);
    auto rotvec = [&](int j) {
        const float* p = &q[j * 4];
        const double s = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]), ang = 2 * std::atan2(s, (double)p[3]);
        return std::array<double, 3>{s > 0 ? p[0] / s * ang : 0, s > 0 ? p[1] / s * ang : 0, s > 0 ? p[2] / s * ang : 0};
    };
    // Model: spine -0.004 rad/L about world X; chest -0.006 about X; shoulder_l 0.008 about Z.
    // Spine's frame is the world's; Spine2 is turned 90 degrees about Y, so world X is its local Z;
    // LeftArm inherits that turn: world Z is its local -X.
    const auto rs = rotvec(spine), rc = rotvec(chest), ra = rotvec(arm);
    CHECK(rs[0] == doctest::Approx(-0.008).epsilon(1e-3));
    CHECK(std::fabs(rc[0]) < 1e-6);
    CHECK(rc[2] == doctest::Approx(-0.012).epsilon(1e-3));
    CHECK(ra[0] == doctest::Approx(-0.016).epsilon(1e-3));
    fs::remove(path);
}

TEST_CASE("bake: unnamed joints with a user joint mapping file") {
    const BreathingModelView m = make_synthetic_model();
    SyntheticModelOptions so;
    so.segments = 30;
    const BreathingModelView body = make_synthetic_model(so);
    std::vector<std::string> names;
    const std::string path = tmp_path("bones.glb"), map = tmp_path("bones_map.json");
    REQUIRE(write_file_atomic(path, skinned_glb(body, "", &names)));
    Character c;
    REQUIRE(import_character(path, {}, c));
    BakeResult r;
    REQUIRE(bake_character(m, c, {}, {}, r));
    // No convention matches bone_0 ...: the skeleton is read off the joint tree.
    CHECK(r.report.alignment == "skeleton");
    CHECK(r.report.joint_convention == "structure");
    const char* canon[] = {"hips", "spine", "spine1", "spine2", "neck", "head", "clavicle_l", "shoulder_l", "elbow_l", "wrist_l",
                           "clavicle_r", "shoulder_r", "elbow_r", "wrist_r", "hip_l", "knee_l", "ankle_l", "hip_r", "knee_r", "ankle_r"};
    std::string json = "{\"joints\": {";
    for (size_t i = 0; i < std::size(canon); ++i) json += (i ? ", \"" : "\"") + std::string(canon[i]) + "\": \"" + names[i] + "\"";
    json += "}}";
    REQUIRE(write_file_atomic(map, json));
    BakeOptions o;
    o.joint_map_path = map;
    REQUIRE(bake_character(m, c, o, {}, r));
    CHECK(r.report.alignment == "skeleton");
    CHECK(r.report.joint_convention == "user");
    CHECK(r.report.pose_joints == 5);
    check_semantics(r.report);
    fs::remove(path), fs::remove(map);
}

namespace {
using CliRun = pneuma_test::ToolRun;
CliRun cli(const std::string& args) { return pneuma_test::run_tool(args); }
}  // namespace

TEST_CASE("pneuma-bake bake and preview on the command line") {
    const BreathingModelView m = make_synthetic_model();
    SyntheticModelOptions so;
    so.segments = 30;
    const BreathingModelView body = make_synthetic_model(so);
    const std::string obj = tmp_path("cli.obj"), pnb = tmp_path("cli.pnb"), glb = tmp_path("cli.glb"), csv = tmp_path("cli.csv"),
                      rep = tmp_path("cli_report"), posed = tmp_path("cli_posed.glb");
    REQUIRE(write_file_atomic(obj, obj_text(body.vertices, body.triangles, 1.0, false)));
    REQUIRE(write_file_atomic(csv, std::string("time_s,s,v\n0,0.5,0\n1.5,0.5,1.2\n3,0.5,0\n")));
    CliRun r = cli("bake --model synthetic --character " + obj + " --out " + pnb + " --gltf " + glb + " --clip " + csv + " --report " + rep);
    INFO(r.out);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("100%") != std::string::npos);  // progress bar on stderr
    CHECK(fs::exists(pnb));
    CHECK(fs::exists(glb));
    pneuma_test::check_gltf_valid({glb});
    const std::vector<uint8_t> js = read_all(rep + ".json");
    const auto j = nlohmann::json::parse(js.begin(), js.end());
    CHECK(j["path"] == "transfer");
    CHECK(j["fidelity"]["max_volume_error"].get<double>() <= kVolumeTol);
    CHECK(fs::exists(rep + ".txt"));
    for (const char* kind : {"_chest.png", "_stomach.png"}) {
        const std::vector<uint8_t> png = read_all(rep + kind);
        REQUIRE(png.size() > 100);
        CHECK(png[1] == 'P');
        CHECK(png[2] == 'N');
        CHECK(png[3] == 'G');
        fs::remove(rep + kind);
    }
    r = cli("info " + pnb);
    CHECK(r.code == 0);
    CHECK(r.out.find("\"basis_count\": 3") != std::string::npos);
    r = cli("preview --asset " + pnb + " --character " + obj + " --s 0.2 --v 2.5 --out " + posed);
    CHECK(r.code == 0);
    pneuma_test::check_gltf_valid({posed});
    Character pc;
    REQUIRE(import_character(posed, {}, pc));
    CHECK(pc.vertex_count() == body.vertices.size() / 3);
    // Errors: a learned model file (reader not in this build), a bad clip line, wrong asset.
    r = cli("bake --model some.pnml --character " + obj + " --out " + pnb);
    CHECK(r.code == 1);
    CHECK(r.out.find("some.pnml") != std::string::npos);
    REQUIRE(write_file_atomic(csv, std::string("0,0.5,0\n1,zero,1\n")));
    r = cli("bake --model synthetic --character " + obj + " --out " + pnb + " --clip " + csv);
    CHECK(r.code == 1);
    CHECK(r.out.find(csv + ":2") != std::string::npos);
    r = cli("preview --asset " + pnb + " --character " + tmp_path("nope.obj") + " --out " + posed);
    CHECK(r.code == 1);
    r = cli("bake --model synthetic --frobnicate 1");
    CHECK(r.code == 2);  // a bad command line
    CHECK(r.out.find("unknown option --frobnicate") != std::string::npos);
    for (const std::string& f : {obj, pnb, glb, csv, rep + ".json", rep + ".txt", posed}) fs::remove(f);
}

TEST_CASE("bake: glTF character with a body and a separate shirt primitive on another node") {
    const BreathingModelView m = make_synthetic_model();
    SyntheticModelOptions so;
    so.segments = 30;
    const BreathingModelView body = make_synthetic_model(so);
    std::vector<float> sx;
    std::vector<uint32_t> st, ssrc;
    make_shirt(body, sx, st, ssrc);
    // Two primitives: body on node 0 ("Body"), shirt on node 1 ("Shirt", translated by +0.1 m in
    // y in the file, its vertices 0.1 m lower, so the world position is the same).
    std::vector<float> x = body.vertices;
    for (size_t i = 0; i < sx.size(); ++i) x.push_back(sx[i] - (i % 3 == 1 ? 0.1f : 0.f));
    std::vector<uint32_t> tri = body.triangles;
    const uint32_t nb = (uint32_t)(body.vertices.size() / 3);
    for (uint32_t i : st) tri.push_back(i + nb);
    Character c = character_from_vertices("two", x, tri);
    c.format = CharacterFormat::Glb;
    CharacterPrimitive p0 = c.primitives[0], p1 = p0;
    p0.name = "Body/0", p0.node = 0, p0.mesh = 0, p0.vertex_count = nb, p0.index_count = (uint32_t)body.triangles.size();
    p1.name = "Shirt/0", p1.node = 1, p1.mesh = 1, p1.first_vertex = nb, p1.vertex_count = (uint32_t)(sx.size() / 3);
    p1.first_index = p0.index_count, p1.index_count = (uint32_t)st.size();
    c.primitives = {p0, p1};
    CharacterNode n0, n1;
    n0.name = "Body", n1.name = "Shirt";
    n1.translation = {0, 0.1, 0};
    c.nodes = {n0, n1};
    c.scene_roots = {0, 1};
    GltfScene scene;
    scene.character = &c;
    std::vector<uint8_t> bytes;
    REQUIRE(write_character_gltf(scene, {}, bytes));
    const fs::path dir = fs::temp_directory_path();
    const std::string in = (dir / "two_primitives.glb").string(), out = (dir / "two_primitives_breathing.glb").string();
    REQUIRE(write_file_atomic(in, bytes));
    Character back;
    REQUIRE(import_character(in, {}, back));
    REQUIRE(back.primitives.size() == 2);
    REQUIRE(back.vertex_count() == c.vertex_count());
    double err = 0;
    for (uint32_t v = nb; v < back.vertex_count(); ++v)
        err = std::max(err, (double)std::fabs(back.positions[v * 3 + 1] - sx[(v - nb) * 3 + 1]));
    CHECK(err < 1e-5);  // node transform applied
    BakeOutputs outs;
    outs.pnb = tmp_path("two.pnb");
    outs.gltf = out;
    BakeResult r;
    REQUIRE(bake_to_files(m, in, {}, {}, outs, {}, r));
    pneuma_test::check_gltf_valid({in, out});
    check_semantics(r.report);
    Glb g;
    REQUIRE(parse_glb(read_all(out), g));
    REQUIRE(g.json["meshes"].size() == 2);
    for (int k = 0; k < 2; ++k) CHECK(g.json["meshes"][k]["primitives"][0]["targets"].size() == m.basis_count);
    // The shirt follows the body beneath it.
    Loaded l;
    load(r.pnb, l);
    const std::vector<float> d = runtime_delta(l.b, 0.5f, 3.f);
    double gap = 0, mx = 0;
    for (size_t i = 0; i < ssrc.size(); ++i) {
        double e = 0, q = 0;
        for (int k = 0; k < 3; ++k) {
            const double a = d[(nb + i) * 3 + k], b = d[size_t(ssrc[i]) * 3 + k];
            e += (a - b) * (a - b), q += b * b;
        }
        gap = std::max(gap, std::sqrt(e)), mx = std::max(mx, std::sqrt(q));
    }
    MESSAGE("separate shirt primitive: max |shirt - body beneath| " << gap * 1e3 << " mm of " << mx * 1e3 << " mm");
    CHECK(gap < 0.25 * mx);
    fs::remove(outs.pnb), fs::remove(in), fs::remove(out);
}

#include "clip_support.hpp"

TEST_CASE("bake: --clip reads a .pnc with the runtime sampler, rest-relative v, and still reads CSV") {
    pneuma_test::ClipAsset a;
    REQUIRE(pneuma_test::procedural_clip(a, PN_BREATH_DEEP, 12.f));
    const fs::path dir = fs::temp_directory_path() / "pneuma_bake_clip_pnc";
    fs::create_directories(dir);
    const std::string pnc = (dir / "deep.pnc").string();
    REQUIRE(write_file_atomic(pnc, std::span<const uint8_t>(a.file)));
    std::vector<BreathSample> samples;
    REQUIRE(load_breath_samples(pnc, 30.f, samples));
    const float duration = pn_clip_duration(&a.clip);
    CHECK(samples.size() == (size_t)std::floor(duration * 30.f) + 1);
    CHECK(samples.front().time_s == 0.f);
    CHECK(samples.back().time_s <= duration);
    float vmin = 1e9f, vmax = -1e9f;
    for (size_t i = 0; i < samples.size(); ++i) {
        if (i) CHECK(samples[i].time_s > samples[i - 1].time_s);
        float v = 0.f, s = 0.f;
        pn_clip_sample(&a.clip, samples[i].time_s, 0, nullptr, &v, &s);  // independent: no cursor
        CHECK(samples[i].v == doctest::Approx(v - a.clip.info->rest_level_l).epsilon(1e-6));
        CHECK(samples[i].s == doctest::Approx(s));
        vmin = std::min(vmin, samples[i].v), vmax = std::max(vmax, samples[i].v);
    }
    CHECK(vmax - vmin > 0.5f);  // deep breathing: a real volume swing, not a flat line

    const std::string csv = (dir / "clip.csv").string();
    {
        std::ofstream f(csv);
        f << "time_s,s,v\n0,0.5,0\n1,0.5,1.5\n";
    }
    REQUIRE(load_breath_samples(csv, 30.f, samples));
    CHECK(samples.size() == 2);
    CHECK_FALSE(load_breath_samples(csv, 0.f, samples));
    fs::remove_all(dir);
}
