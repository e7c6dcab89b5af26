// The learning pipeline (paper sections 4-6) on the test fixture's corpus (corpus_fixture.hpp),
// whose ground truth the learner never sees. Issue 4's accuracy targets (Poisson
// reconstruction, principal angles, trial types, held-out prediction, same bytes) run on
// synth's own corpus in test_learn_synth.cpp. The fixture stays for what synth cannot give:
// a 146-vertex template small enough for the golden .pnml and its byte-level damage tests, a
// corpus with only one trial type (synth always scans normal, chest and stomach trials) for
// the sparse and empty type bins, the memory-budget spill on a tiny shape matrix, and exact
// closed-form fields for the region-volume invariants.
#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>

#include "corpus_fixture.hpp"
#include "model_edit.hpp"
#include "pneuma/baker/breathscape.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/learn.hpp"
#include "pneuma/baker/model_file.hpp"
#include "pneuma/baker/training_report.hpp"
#include "pneuma/pneuma.h"

using namespace pneuma::baker;
using pneuma_test::FixtureCorpus;
using pneuma_test::FixtureOptions;

namespace {

struct Learned {
    LearnedModel model;
    LearnReport report;
};

// One learned model over the default fixture, shared by the tests below.
FixtureCorpus& fixture() {
    static FixtureCorpus corpus{FixtureOptions{}};
    return corpus;
}
const Learned& learned() {
    static Learned l = [] {
        Learned r;
        const Status s = learn_model(fixture(), LearnOptions{}, {}, r.model, &r.report);
        REQUIRE_MESSAGE(s.ok(), s.message());
        return r;
    }();
    return l;
}

}  // namespace

TEST_CASE("BreathSCAPE keeps the feet in place and the volume follows v") {
    const Learned& l = learned();
    BreathScape scape;
    REQUIRE(scape.init(l.model).ok());
    const TemplateMesh& mesh = l.model.mesh;
    REQUIRE(!mesh.anchor.empty());
    auto anchor_centre = [&](const std::vector<double>& x) {
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        for (uint32_t i : mesh.anchor) c += Eigen::Vector3d(x[i * 3], x[i * 3 + 1], x[i * 3 + 2]);
        return Eigen::Vector3d(c / double(mesh.anchor.size()));
    };
    auto volume = [&](const std::vector<double>& x) {
        std::vector<float> f(x.begin(), x.end());
        return mesh_volume_l(mesh, f.data());
    };
    BreathParams p;
    p.s = 0.5;
    p.v = 0;
    std::vector<double> x0, x1;
    scape.reconstruct(p, x0);
    p.v = 1.0;
    scape.reconstruct(p, x1);
    CHECK((anchor_centre(x1) - anchor_centre(x0)).norm() < 1e-9);
    const double dv = volume(x1) - volume(x0);
    MESSAGE("volume change at v = 1 L: " << dv << " L");
    CHECK(dv == doctest::Approx(1.0).epsilon(0.1));
}

TEST_CASE("sparse and empty type bins are flagged and reported, not extrapolated") {
    FixtureOptions o;
    o.subjects = 4;
    o.trials_per_subject = 1;  // "normal" trials only: types in [0.35, 0.65]
    o.scans_per_trial = 5;
    FixtureCorpus c(o);
    LearnedModel model;
    LearnReport rep;
    REQUIRE(learn_model(c, LearnOptions{}, {}, model, &rep).ok());
    REQUIRE(model.bins.size() == 10);
    CHECK(model.bins[0].state == PN_BIN_OUTSIDE);
    CHECK(model.bins[9].state == PN_BIN_OUTSIDE);
    CHECK(model.table_header.s_min >= 0.3f);
    CHECK(model.table_header.s_max <= 0.7f);
    bool outside_warned = false;
    for (const std::string& w : rep.warnings) outside_warned |= w.find("outside the observed types") != std::string::npos;
    CHECK(outside_warned);
    const std::string summary = training_summary(rep, model);
    CHECK(summary.find("bin") != std::string::npos);
}

TEST_CASE("bad input fails with a clear message") {
    FixtureOptions o;
    o.subjects = 2;
    o.trials_per_subject = 1;
    o.scans_per_trial = 3;
    FixtureCorpus c(o);
    LearnedModel model;
    LearnOptions opt;
    opt.components = 0;
    Status s = learn_model(c, opt, {}, model);
    CHECK(!s.ok());
    CHECK(s.message().find("components") != std::string::npos);
    // Cancelling through the progress callback.
    Progress cancel{[](void*, float f, const char*) { return f < 0.5f; }, nullptr};
    s = learn_model(c, LearnOptions{}, cancel, model);
    CHECK(!s.ok());
    CHECK(s.message().find("cancelled") != std::string::npos);
}

// tests/data/golden_v1.pnml was written by
//   pneuma_make_corpus DIR --subjects 4 --trials 3 --scans 5 --rings 24 --ring-vertices 6
//   pneuma-bake learn DIR --out golden_v1.pnml --components 4
// Every later reader must load it; re-serializing it gives the same bytes.
TEST_CASE("golden v1 .pnml decodes") {
    AlignedBytes bytes;
    REQUIRE(read_file(std::string(PNEUMA_TEST_DATA) + "/golden_v1.pnml", bytes).ok());
    LearnedModel m;
    const Status s = read_model(bytes.span(), "golden_v1.pnml", m);
    REQUIRE_MESSAGE(s.ok(), s.message());
    CHECK(m.mesh.vertex_count() == 146);
    CHECK(m.mesh.triangle_count() == 288);
    CHECK(m.part_count() == 6);
    CHECK(m.mesh.part_names[4] == "chest");
    CHECK(m.basis_count == 4);
    CHECK(m.subject_count == 4);
    CHECK(m.scan_count == 60);
    CHECK(m.bins.size() == 10);
    CHECK(m.has_gender[0]);
    CHECK(m.has_gender[1]);
    std::vector<uint8_t> again;
    REQUIRE(write_model(m, again).ok());
    CHECK(std::equal(again.begin(), again.end(), bytes.data(), bytes.data() + bytes.size()));
    BreathScape scape;
    REQUIRE(scape.init(m).ok());
    BreathParams p;
    p.v = 1.0;
    std::vector<double> x;
    scape.reconstruct(p, x);
    REQUIRE(x.size() == 146 * 3);
    for (double c : x) REQUIRE(std::isfinite(c));
}

namespace {
// The golden model with one section's bytes changed by `edit` and the checksum made right.
template <class Edit>
Status read_edited(uint32_t kind, Edit edit) {
    return pneuma_test::read_edited_model(std::string(PNEUMA_TEST_DATA) + "/golden_v1.pnml", kind, edit);
}
}  // namespace

TEST_CASE("the .pnml reader rejects inconsistent models with a message naming the field") {
    auto put32 = [](uint8_t* p, size_t off, uint32_t v) { std::memcpy(p + off, &v, 4); };
    Status s = read_edited(PN_SECTION_MODEL_INFO, [&](uint8_t* p, uint64_t) { put32(p, 0, 0xFFFFFFFFu); });
    CHECK(!s.ok());
    CHECK(s.message().find("vertex_count") != std::string::npos);
    s = read_edited(PN_SECTION_MODEL_INFO, [&](uint8_t* p, uint64_t) { put32(p, 12, 5); });  // basis_count
    CHECK(!s.ok());
    CHECK(s.message().find("GBAS") != std::string::npos);
    s = read_edited(PN_SECTION_TEMPLATE_TRIANGLES, [&](uint8_t* p, uint64_t) { put32(p, 0, 100000); });
    CHECK(!s.ok());
    CHECK(s.message().find("vertex") != std::string::npos);
    s = read_edited(PN_SECTION_SHAPE_BASES, [&](uint8_t* p, uint64_t) {
        const float nan = std::nanf("");
        std::memcpy(p + 40, &nan, 4);
    });
    CHECK(!s.ok());
    CHECK(s.message().find("NaN") != std::string::npos);
    s = read_edited(PN_SECTION_TEMPLATE_LABELS, [&](uint8_t* p, uint64_t) { p[0] = 200; });  // part label
    CHECK(!s.ok());
    CHECK(s.message().find("part") != std::string::npos);
    // Random single-byte damage anywhere in a section: a clear error or a valid model, never a crash.
    uint64_t state = 12345;
    for (uint32_t kind : {PN_SECTION_MODEL_INFO, PN_SECTION_TEMPLATE_TRIANGLES, PN_SECTION_TYPE_BINS, PN_SECTION_POSE,
                          PN_SECTION_WEIGHTS, PN_SECTION_PART_NAMES, PN_SECTION_META}) {
        for (int k = 0; k < 40; ++k) {
            state = state * 6364136223846793005ull + 1442695040888963407ull;
            const uint64_t r = state >> 16;
            s = read_edited(kind, [&](uint8_t* p, uint64_t size) { p[r % size] ^= uint8_t(1u << (r >> 40) % 8); });
            if (!s.ok()) CHECK(s.message().rfind("edited.pnml", 0) == 0);
        }
    }
}

TEST_CASE("a shape matrix above the memory budget goes to a mapped temporary file, with the same model") {
    FixtureOptions o;
    o.subjects = 3;
    o.scans_per_trial = 4;
    FixtureCorpus c(o);
    LearnedModel a, b;
    LearnReport ra, rb;
    REQUIRE(learn_model(c, LearnOptions{}, {}, a, &ra).ok());
    LearnOptions small;
    small.max_memory_bytes = 1 << 20;
    const Status s = learn_model(c, small, {}, b, &rb);
    REQUIRE_MESSAGE(s.ok(), s.message());
    CHECK(!ra.s_matrix_spilled);
    CHECK(rb.s_matrix_spilled);
    std::vector<uint8_t> ba, bb;
    REQUIRE(write_model(a, ba).ok());
    REQUIRE(write_model(b, bb).ok());
    CHECK(ba == bb);
    small.spill_directory = "/nonexistent/dir";
    const Status bad = learn_model(c, small, {}, b);
    CHECK(!bad.ok());
    CHECK(bad.message().find("/nonexistent/dir") != std::string::npos);
}

TEST_CASE("region volumes are closed per boundary loop: rigid-motion invariant, additive, and see their own change") {
    FixtureCorpus& c = fixture();
    const TemplateMesh& m = c.mesh();
    const size_t V = m.vertex_count();
    const double chest = region_volume_l(m, m.vertices.data(), PN_REGION_CHEST);
    const double stomach = region_volume_l(m, m.vertices.data(), PN_REGION_STOMACH);
    CHECK(chest > 0);
    CHECK(stomach > 0);
    // A rigid motion of everything changes nothing.
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    std::vector<float> x(V * 3);
    for (size_t i = 0; i < V; ++i) {
        const Eigen::Vector3d p = R * Eigen::Vector3d(m.vertices[i * 3], m.vertices[i * 3 + 1], m.vertices[i * 3 + 2]) + Eigen::Vector3d(0.5, -1, 2);
        for (int k = 0; k < 3; ++k) x[i * 3 + k] = (float)p[k];
    }
    CHECK(region_volume_l(m, x.data(), PN_REGION_CHEST) == doctest::Approx(chest).epsilon(1e-5));
    CHECK(region_volume_l(m, x.data(), PN_REGION_STOMACH) == doctest::Approx(stomach).epsilon(1e-5));
    // One litre of the chest field: the chest gains about a litre, the stomach nothing.
    for (size_t i = 0; i < V * 3; ++i) x[i] = m.vertices[i] + c.truth().chest_field[i];
    CHECK(region_volume_l(m, x.data(), PN_REGION_CHEST) - chest == doctest::Approx(1.0).epsilon(0.05));
    CHECK(std::fabs(region_volume_l(m, x.data(), PN_REGION_STOMACH) - stomach) < 0.02);
}

TEST_CASE("the chest share is one definition: closed regions, seams welded, chest / (chest + stomach) change") {
    FixtureCorpus& c = fixture();
    const TemplateMesh& m = c.mesh();
    const size_t V = m.vertex_count(), F = m.triangle_count();
    TorsoRegions welded;
    welded.init(m);
    // The same surface split at every edge (each triangle with its own three vertices), as a
    // glTF character split along UV seams is: the same loops and volumes.
    std::vector<uint32_t> tri(F * 3);
    std::vector<float> rest(F * 9);
    for (size_t t = 0; t < F; ++t)
        for (int k = 0; k < 3; ++k) {
            tri[t * 3 + k] = uint32_t(t * 3 + k);
            for (int d = 0; d < 3; ++d) rest[(t * 3 + k) * 3 + d] = m.vertices[size_t(m.triangles[t * 3 + k]) * 3 + d];
        }
    TorsoRegions split;
    split.init(tri.data(), F, m.region.data(), rest.data(), F * 3);
    CHECK(split.loop_count(PN_REGION_CHEST) == welded.loop_count(PN_REGION_CHEST));
    CHECK(split.loop_count(PN_REGION_STOMACH) == welded.loop_count(PN_REGION_STOMACH));
    const TorsoVolumes w0 = welded.volumes_l(m.vertices.data()), s0 = split.volumes_l(rest.data());
    CHECK(s0.chest_l == doctest::Approx(w0.chest_l).epsilon(1e-9));
    CHECK(s0.stomach_l == doctest::Approx(w0.stomach_l).epsilon(1e-9));
    CHECK(w0.chest_l == doctest::Approx(region_volume_l(m, m.vertices.data(), PN_REGION_CHEST)).epsilon(1e-12));
    // A breath of type 0.3 on the fixture's known fields: chest share 0.3.
    std::vector<float> x(V * 3), xs(F * 9);
    for (size_t i = 0; i < V * 3; ++i) x[i] = m.vertices[i] + 0.3f * c.truth().chest_field[i] + 0.7f * c.truth().stomach_field[i];
    for (size_t t = 0; t < F; ++t)
        for (int k = 0; k < 3; ++k)
            for (int d = 0; d < 3; ++d) xs[(t * 3 + k) * 3 + d] = x[size_t(m.triangles[t * 3 + k]) * 3 + d];
    const double share = chest_share(w0, welded.volumes_l(x.data()));
    CHECK(share == doctest::Approx(0.3).epsilon(0.05 / 0.3));
    CHECK(chest_share(s0, split.volumes_l(xs.data())) == doctest::Approx(share).epsilon(1e-9));
    CHECK(std::isnan(chest_share(w0, w0)));
}

TEST_CASE("components 1-2: the fitted chest and stomach plane by default, plain PCA with chest_stomach_plane off or a single type") {
    const Learned& l = learned();
    REQUIRE(l.report.plane.applied);
    CHECK(l.report.plane.trials > 2);
    CHECK(l.report.plane.type_max - l.report.plane.type_min >= 0.2f);
    CHECK(l.report.component_variance.size() == l.model.basis_count);
    // Orthonormal components, every coefficient rising with volume.
    const size_t R = l.model.mesh.triangle_count() * 9;
    for (uint32_t a = 0; a < l.model.basis_count; ++a) {
        CHECK(l.model.components[a].volume_correlation >= 0.f);
        for (uint32_t b = 0; b <= a; ++b) {
            double d = 0;
            for (size_t r = 0; r < R; ++r) d += double(l.model.bases[a * R + r]) * l.model.bases[b * R + r];
            CHECK(d == doctest::Approx(a == b ? 1.0 : 0.0).epsilon(1e-3).scale(1.0));
        }
    }
    CHECK(training_summary(l.report, l.model).find("components 1-2: the chest and stomach directions") != std::string::npos);
    // Plain PCA: each component's variance is its eigenvalue, in decreasing order.
    LearnOptions o;
    o.chest_stomach_plane = false;
    LearnedModel pca;
    LearnReport rep;
    REQUIRE(learn_model(fixture(), o, {}, pca, &rep).ok());
    CHECK_FALSE(rep.plane.applied);
    for (uint32_t m = 0; m < pca.basis_count; ++m) CHECK(rep.component_variance[m] == doctest::Approx(rep.eigenvalues[m]).epsilon(1e-6));
    // The plane is a rotation of the principal components: the same span, hence the same trial
    // types and the same total variance.
    {
        REQUIRE(pca.basis_count == l.model.basis_count);
        Eigen::MatrixXd A(R, pca.basis_count), B(R, pca.basis_count);
        for (uint32_t m = 0; m < pca.basis_count; ++m)
            for (size_t r = 0; r < R; ++r) A(r, m) = pca.bases[m * R + r], B(r, m) = l.model.bases[m * R + r];
        const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(A.transpose() * B).singularValues();
        CHECK(sv.minCoeff() > 0.9999);  // every principal angle below 0.8 degrees
        REQUIRE(rep.trials.size() == l.report.trials.size());
        for (size_t t = 0; t < rep.trials.size(); ++t)
            if (rep.trials[t].used) CHECK(rep.trials[t].type == doctest::Approx(l.report.trials[t].type).epsilon(1e-4).scale(1.0));
        CHECK(pca.variance_explained == doctest::Approx(l.model.variance_explained).epsilon(1e-4));
    }
    // One trial (one type) cannot tell chest from stomach: plain PCA, with a warning.
    FixtureOptions fo;
    fo.subjects = 1;
    fo.trials_per_subject = 1;
    fo.scans_per_trial = 6;
    FixtureCorpus narrow(fo);
    REQUIRE(learn_model(narrow, LearnOptions{}, {}, pca, &rep).ok());
    bool warned = false;
    for (const std::string& w : rep.warnings) warned |= w.find("components 1-2 are the plain principal components") != std::string::npos;
    CHECK_MESSAGE((!rep.plane.applied && warned), "types " << rep.plane.type_min << " .. " << rep.plane.type_max);
}
