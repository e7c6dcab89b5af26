// The learning pipeline (paper sections 4-6) on the test fixture's synthetic corpus
// (corpus_fixture.hpp), whose ground truth the learner never sees.
#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>

#include "corpus_fixture.hpp"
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

// Part rotations applied to the shape gradients: R_l S_t per triangle (eq. 4 with Q = I).
std::vector<double> posed_gradients(const TemplateMesh& m, const ScanFit& fit) {
    const size_t F = m.triangle_count(), P = m.part_names.size();
    std::vector<double> R(P * 9), g(F * 9);
    for (size_t l = 0; l < P; ++l) {
        const double r[3] = {fit.pose[l * 3], fit.pose[l * 3 + 1], fit.pose[l * 3 + 2]};
        axis_angle_to_matrix(r, &R[l * 9]);
    }
    for (size_t t = 0; t < F; ++t) {
        const double* Rl = &R[m.part[t] * 9];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                double acc = 0;
                for (int k = 0; k < 3; ++k) acc += Rl[i * 3 + k] * fit.shape[t * 9 + k * 3 + j];
                g[t * 9 + i * 3 + j] = acc;
            }
    }
    return g;
}

// Largest principal angle (degrees) between the column spans of A and B.
double principal_angle_deg(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
    const Eigen::MatrixXd Qa = Eigen::HouseholderQR<Eigen::MatrixXd>(A).householderQ() * Eigen::MatrixXd::Identity(A.rows(), A.cols());
    const Eigen::MatrixXd Qb = Eigen::HouseholderQR<Eigen::MatrixXd>(B).householderQ() * Eigen::MatrixXd::Identity(B.rows(), B.cols());
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(Qa.transpose() * Qb).singularValues();
    return std::acos(std::clamp(sv.minCoeff(), -1.0, 1.0)) * 180.0 / M_PI;
}

}  // namespace

TEST_CASE("a scan's own S, through the Poisson solve, reproduces the scan within 0.5 mm RMS") {
    FixtureCorpus& c = fixture();
    TemplateMesh mesh = c.mesh();
    resolve_anchor(mesh);
    ShapeFitter fitter;
    REQUIRE(fitter.init(mesh, LearnOptions{}.beta).ok());
    PoissonSolver poisson;
    REQUIRE(poisson.init(mesh).ok());
    double worst = 0;
    for (size_t i : {size_t(0), size_t(7), c.scan_count() / 2, c.scan_count() - 1}) {
        Scan scan;
        REQUIRE(c.read(i, scan).ok());
        ScanFit fit;
        fitter.fit(scan.vertices.data(), fit);
        const std::vector<double> g = posed_gradients(mesh, fit);
        std::vector<double> x(mesh.vertex_count() * 3);
        poisson.solve(g.data(), x.data());
        worst = std::max(worst, pneuma_test::aligned_rms(x, scan.vertices));
    }
    MESSAGE("worst Poisson reconstruction RMS: " << worst * 1e3 << " mm (vertex noise " << FixtureOptions{}.noise_mm << " mm per axis)");
    CHECK(worst < 0.5e-3);
}

TEST_CASE("the first two components span the generator's chest and stomach directions") {
    const Learned& l = learned();
    FixtureCorpus& c = fixture();
    TemplateMesh mesh = c.mesh();
    ShapeFitter fitter;
    REQUIRE(fitter.init(mesh, l.model.beta).ok());
    // The generator's directions in the gradient domain: S of the template displaced by one
    // litre of each field, minus S of the template.
    ScanFit rest, chest, stomach;
    fitter.fit(mesh.vertices.data(), rest);
    std::vector<float> x(mesh.vertices.size());
    for (size_t i = 0; i < x.size(); ++i) x[i] = mesh.vertices[i] + c.truth().chest_field[i];
    fitter.fit(x.data(), chest);
    for (size_t i = 0; i < x.size(); ++i) x[i] = mesh.vertices[i] + c.truth().stomach_field[i];
    fitter.fit(x.data(), stomach);
    const size_t R = mesh.triangle_count() * 9;
    Eigen::MatrixXd truth(R, 2), learnt(R, 2);
    for (size_t r = 0; r < R; ++r) {
        truth(r, 0) = chest.shape[r] - rest.shape[r];
        truth(r, 1) = stomach.shape[r] - rest.shape[r];
        learnt(r, 0) = l.model.bases[r];
        learnt(r, 1) = l.model.bases[R + r];
    }
    const double angle = principal_angle_deg(truth, learnt);
    MESSAGE("largest principal angle: " << angle << " degrees (vertex noise " << FixtureOptions{}.noise_mm << " mm per axis, "
                                        << fixture().scan_count() << " scans); variance explained by the first two: "
                                        << l.model.components[0].variance_explained + l.model.components[1].variance_explained);
    CHECK(angle <= 10.0);
}

TEST_CASE("recovered trial types match the ground truth within 0.05 mean absolute error") {
    const Learned& l = learned();
    const auto& truth = fixture().truth();
    REQUIRE(l.report.trials.size() == truth.trials.size());
    double err = 0, worst = 0;
    for (size_t t = 0; t < truth.trials.size(); ++t) {
        const TrialReport& tr = l.report.trials[t];
        REQUIRE(tr.trial == truth.trials[t].name);
        REQUIRE(tr.subject == "s" + std::to_string(100 + truth.trials[t].subject));
        CHECK(tr.used);
        const double e = std::fabs(tr.type - truth.trials[t].type);
        err += e;
        worst = std::max(worst, e);
    }
    err /= double(truth.trials.size());
    MESSAGE("type MAE " << err << ", worst " << worst << " over " << truth.trials.size() << " trials");
    CHECK(err <= 0.05);
}

TEST_CASE("the model predicts a held-out subject's scans from (s, v) near the noise floor") {
    FixtureOptions o;
    FixtureCorpus c(o);
    const auto& truth = c.truth();
    const uint32_t held = o.subjects - 1;
    std::vector<size_t> train, test;
    for (size_t i = 0; i < c.scan_count(); ++i) (truth.trials[c.trial_of(i)].subject == held ? test : train).push_back(i);
    pneuma_test::SubsetSource source(c, train);
    LearnedModel model;
    REQUIRE(learn_model(source, LearnOptions{}, {}, model).ok());
    TemplateMesh mesh = c.mesh();
    resolve_anchor(mesh);
    ShapeFitter fitter;
    REQUIRE(fitter.init(mesh, model.beta).ok());
    // The held-out subject's intrinsic shape and static pose as the learner defines them: the
    // mean S and mean pose of the subject's scans; v against the mean mesh's volume.
    const size_t V = mesh.vertex_count(), F = mesh.triangle_count(), P = mesh.part_names.size();
    std::vector<float> D(F * 9, 0.f), a(P * 3, 0.f), mean(V * 3, 0.f);
    std::vector<std::vector<float>> scans(test.size());
    std::vector<double> vol(test.size());
    for (size_t k = 0; k < test.size(); ++k) {
        Scan s;
        REQUIRE(c.read(test[k], s).ok());
        ScanFit fit;
        fitter.fit(s.vertices.data(), fit);
        for (size_t r = 0; r < F * 9; ++r) D[r] += fit.shape[r] / float(test.size());
        for (size_t r = 0; r < P * 3; ++r) a[r] += fit.pose[r] / float(test.size());
        for (size_t r = 0; r < V * 3; ++r) mean[r] += s.vertices[r] / float(test.size());
        vol[k] = fit.volume_l;
        scans[k] = std::move(s.vertices);
    }
    const double rest_volume = mesh_volume_l(mesh, mean.data());
    BreathScape scape;
    REQUIRE(scape.init(model).ok());
    double ss = 0, ss_rest = 0;
    for (size_t k = 0; k < test.size(); ++k) {
        BreathParams p;
        p.s = truth.trials[c.trial_of(test[k])].type;
        p.v = vol[k] - rest_volume;
        p.gender = truth.subject_sex[held] == Sex::female ? 1.0 : 0.0;
        p.intrinsic_shape = D.data();
        p.pose = a.data();
        std::vector<double> x;
        scape.reconstruct(p, x);
        const double e = pneuma_test::aligned_rms(x, scans[k]);
        p.v = 0;
        p.pose_intensity = 0;
        p.s = 0.5;
        scape.reconstruct(p, x);
        const double e0 = pneuma_test::aligned_rms(x, scans[k]);
        ss += e * e;
        ss_rest += e0 * e0;
    }
    const double rms = std::sqrt(ss / test.size()), rms_rest = std::sqrt(ss_rest / test.size());
    const double floor = o.noise_mm * 1e-3 * std::sqrt(3.0);  // RMS length of the vertex noise
    MESSAGE("held-out prediction RMS " << rms * 1e3 << " mm; noise floor " << floor * 1e3 << " mm; without breathing "
                                       << rms_rest * 1e3 << " mm");
    CHECK(rms < 1.5 * floor);
    CHECK(rms < 0.5 * rms_rest);
}

TEST_CASE("the same corpus gives the same model bytes, whatever the thread count") {
    const Learned& l = learned();
    std::vector<uint8_t> a, b, c;
    REQUIRE(write_model(l.model, a).ok());
    LearnOptions one;
    one.threads = 1;
    LearnedModel m1;
    REQUIRE(learn_model(fixture(), one, {}, m1).ok());
    REQUIRE(write_model(m1, b).ok());
    CHECK(a == b);
    LearnedModel back;
    const Status s = read_model(a, "model", back);
    REQUIRE_MESSAGE(s.ok(), s.message());
    REQUIRE(write_model(back, c).ok());
    CHECK(a == c);
}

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
// The golden model with one section's bytes changed by `edit` and the checksum made right, so
// the change reaches the model reader's own validation.
template <class Edit>
Status read_edited(uint32_t kind, Edit edit) {
    AlignedBytes bytes;
    REQUIRE(read_file(std::string(PNEUMA_TEST_DATA) + "/golden_v1.pnml", bytes).ok());
    pn_container c;
    REQUIRE(pn_container_open(bytes.data(), bytes.size(), PN_MAGIC_MODEL, PN_MODEL_VERSION, &c) == PN_OK);
    uint64_t size = 0;
    const uint8_t* at = (const uint8_t*)pn_container_section(&c, kind, &size);
    REQUIRE(at);
    edit(bytes.data() + (at - bytes.data()), size);
    const uint32_t crc = pn_crc32(0, bytes.data() + PN_HEADER_SIZE, bytes.size() - PN_HEADER_SIZE);
    std::memcpy(bytes.data() + 24, &crc, 4);
    LearnedModel m;
    return read_model(bytes.span(), "edited.pnml", m);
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
