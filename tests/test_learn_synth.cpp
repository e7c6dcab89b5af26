// Issue 4's learning targets on synth's own corpus (write_synthetic_corpus over the default
// body template), with its ground truth kept apart: learn reads the corpus directory through
// open_corpus (manifest and scans only); the tests read ground_truth.json through
// read_synth_ground_truth and rebuild each subject's generator (Breather) from it.
// The template comes from the body tests' cache (tests/CMakeLists.txt, body_template fixture).
#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <thread>
#include <unistd.h>

#include "corpus_fixture.hpp"
#include "pneuma/baker/body_template.hpp"
#include "pneuma/baker/breathing.hpp"
#include "pneuma/baker/breathscape.hpp"
#include "pneuma/baker/corpus.hpp"
#include "pneuma/baker/learn.hpp"
#include "pneuma/baker/model_file.hpp"
#include "pneuma/baker/poisson.hpp"
#include "pneuma/baker/shape_space.hpp"
#include "pneuma/baker/synth_corpus.hpp"

using namespace pneuma::baker;
namespace fs = std::filesystem;

namespace {

// The corpus of these tests: small enough to synthesize and learn in a few seconds.
constexpr int kSubjects = 8, kScansPerTrial = 8, kExtremes = 2;
constexpr uint64_t kSeed = 11;
// The corpus of the component-direction tests: 48 subjects, 1,920 scans (about 2 minutes to
// synthesize and learn in Release, 1.5 GB of shape matrix). The directions are fitted to the
// trials' slopes, whose noise falls with the number of scans: components 1-2 are 12 deg from
// synth's directions with 8 subjects x 8 scans, 8 deg with 24 x 10 and 4.4 deg with 48 x 12
// (22, 13 and 8.7 deg in the gradient domain), measured before the stomach trials spread over
// s 0.05-0.65; 48 x 12 now gives 4.8 and 9.0 deg.
constexpr int kPlaneSubjects = 48, kPlaneScansPerTrial = 12;

struct SynthCorpus {
    std::string dir;
    std::unique_ptr<ScanSource> source;
    SynthGroundTruth truth;
    std::map<std::string, size_t> subject_index;  // id -> truth.subjects index
    SynthCorpus(int subjects, int scans_per_trial, const char* name) {
        dir = (fs::temp_directory_path() / (std::string(name) + "_" + std::to_string(::getpid()))).string();
        fs::remove_all(dir);
        SynthOptions o;
        o.subjects = subjects;
        o.scans_per_trial = scans_per_trial;
        o.extremes = kExtremes;
        o.seed = kSeed;
        const Status w = write_synthetic_corpus(default_template(), o, dir);
        REQUIRE_MESSAGE(w.ok(), w.message());
        REQUIRE(open_corpus(dir, source).ok());
        REQUIRE(read_synth_ground_truth(dir, truth).ok());
        REQUIRE(truth.scans.size() == source->scan_count());
        for (size_t j = 0; j < truth.subjects.size(); ++j) subject_index[truth.subjects[j].id] = j;
    }
    ~SynthCorpus() { fs::remove_all(dir); }
};

SynthCorpus& corpus() {
    static SynthCorpus c(kSubjects, kScansPerTrial, "pneuma_learn_synth");
    return c;
}
SynthCorpus& plane_corpus() {
    static SynthCorpus c(kPlaneSubjects, kPlaneScansPerTrial, "pneuma_learn_synth_plane");
    return c;
}

struct Learned {
    LearnedModel model;
    LearnReport report;
};
Learned learn_on(SynthCorpus& c) {
    Learned r;
    const Status s = learn_model(*c.source, LearnOptions{}, {}, r.model, &r.report);
    REQUIRE_MESSAGE(s.ok(), s.message());
    return r;
}
const Learned& learned() {
    static Learned l = learn_on(corpus());
    return l;
}
const Learned& learned_plane() {
    static Learned l = learn_on(plane_corpus());
    return l;
}

std::vector<float> to_floats(const std::vector<Vec3>& p) {
    std::vector<float> x(p.size() * 3);
    for (size_t i = 0; i < p.size(); ++i)
        for (int k = 0; k < 3; ++k) x[i * 3 + k] = (float)p[i][k];
    return x;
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

TEST_CASE("synth corpus: a scan's own S, through the Poisson solve, reproduces the scan within 0.5 mm RMS after rigid alignment") {
    SynthCorpus& c = corpus();
    TemplateMesh mesh = c.source->mesh();
    resolve_anchor(mesh);
    ShapeFitter fitter;
    REQUIRE(fitter.init(mesh, LearnOptions{}.beta).ok());
    PoissonSolver poisson;
    REQUIRE(poisson.init(mesh).ok());
    double worst = 0;
    const size_t n = c.source->scan_count();
    for (size_t i : {size_t(0), size_t(7), n / 2, n - 1}) {
        Scan scan;
        REQUIRE(c.source->read(i, scan).ok());
        ScanFit fit;
        fitter.fit(scan.vertices.data(), fit);
        const std::vector<double> g = posed_gradients(mesh, fit);
        std::vector<double> x(mesh.vertex_count() * 3);
        poisson.solve(g.data(), x.data());
        worst = std::max(worst, pneuma_test::aligned_rms(x, scan.vertices));
    }
    MESSAGE("worst Poisson reconstruction RMS: " << worst * 1e3 << " mm over " << mesh.vertex_count() << " vertices");
    CHECK(worst < 0.5e-3);
}

namespace {
// The generator's chest and stomach directions in the gradient domain, averaged over the
// corpus's subjects (each rebuilt from the ground truth): S of one litre of pure chest (s = 1)
// or pure stomach (s = 0) breathing, with the generator's breathing pose and without its drift
// and noise, minus S of the subject's rest body. Also the largest principal angle against the
// single subject furthest from the learned span.
Eigen::MatrixXd generator_directions(SynthCorpus& c, const LearnedModel& model, const Eigen::MatrixXd& learnt, double* worst_subject,
                                     bool pose = true, Eigen::MatrixXd* per_subject = nullptr) {
    const RiggedBody& tmpl = default_template();
    const TemplateMesh& mesh = c.source->mesh();
    ShapeFitter fitter;
    REQUIRE(fitter.init(mesh, model.beta).ok());
    const size_t R = mesh.triangle_count() * 9;
    Eigen::MatrixXd mean_truth = Eigen::MatrixXd::Zero(R, 2);
    *worst_subject = 0;
    if (per_subject) per_subject->resize(R, 2 * c.truth.subjects.size());
    size_t j = 0;
    for (const SynthSubjectTruth& st : c.truth.subjects) {
        const ShapedBody body = make_body(tmpl, st.shape);
        const Breather br(tmpl, body, st.traits);
        ScanFit rest;
        const std::vector<float> x0 = to_floats(body.positions);
        fitter.fit(x0.data(), rest);
        Eigen::MatrixXd truth(R, 2);
        for (int k = 0; k < 2; ++k) {
            BreathTarget t;
            t.v_l = 1.0;
            t.s = k ? 0.0 : 1.0;
            t.seed = 0;
            t.pose = pose;
            const BreathScan b = br.breathe(t);
            const std::vector<float> x = to_floats(b.positions);
            ScanFit moved;
            fitter.fit(x.data(), moved);
            for (size_t r = 0; r < R; ++r) truth(r, k) = moved.shape[r] - rest.shape[r];
        }
        mean_truth += truth / double(c.truth.subjects.size());
        if (per_subject) per_subject->middleCols(2 * j++, 2) = truth;
        *worst_subject = std::max(*worst_subject, principal_angle_deg(truth, learnt));
    }
    return mean_truth;
}

// Gradient-domain directions (columns, 9 per triangle) as the vertex displacements they make on
// the template (the Poisson solve of eq. 4 with the parts unrotated, feet anchored): what a
// component or a generator direction moves, in metres per unit.
Eigen::MatrixXd displacements(const Eigen::MatrixXd& grads) {
    TemplateMesh mesh = corpus().source->mesh();
    resolve_anchor(mesh);
    DisplacementPoisson dp;
    REQUIRE(dp.init(mesh.vertices, mesh.triangles, mesh.anchor).ok());
    Eigen::MatrixXd out(mesh.vertex_count() * 3, grads.cols());
    std::vector<double> u;
    for (Eigen::Index k = 0; k < grads.cols(); ++k) {
        const Eigen::VectorXd g = grads.col(k);
        dp.solve(g.data(), u);
        out.col(k) = Eigen::Map<const Eigen::VectorXd>(u.data(), (Eigen::Index)u.size());
    }
    return out;
}

Eigen::MatrixXd first_components(const LearnedModel& model, uint32_t k) {
    const size_t R = model.mesh.triangle_count() * 9;
    REQUIRE(model.basis_count >= k);
    Eigen::MatrixXd G(R, k);
    for (uint32_t m = 0; m < k; ++m)
        for (size_t r = 0; r < R; ++r) G(r, m) = model.bases[m * R + r];
    return G;
}
}  // namespace

// Components 1-2 against the generator's chest and stomach directions, on the larger corpus
// (kPlaneSubjects), in both domains: in the gradient domain (the components themselves, 9 numbers
// per triangle) and between the motions they make (each direction as the vertex displacement of
// the Poisson solve on the template). The gradient-domain angle is about twice the other: the
// registration noise's high spatial frequencies, which the solve turns into next to no motion,
// carry much of a learned direction's gradient-domain error.
struct DirectionAngles {
    double both = 0, chest = 0, stomach = 0, first = 0;  // displacement space
    double both_gradient = 0, first_gradient = 0;
};
DirectionAngles direction_angles(const Learned& l) {
    const Eigen::MatrixXd G = first_components(l.model, 2);
    double worst = 0;
    const Eigen::MatrixXd truth = generator_directions(plane_corpus(), l.model, G, &worst);
    const Eigen::MatrixXd Ut = displacements(truth), Ug = displacements(G);
    DirectionAngles a;
    a.both = principal_angle_deg(Ut, Ug);
    a.chest = principal_angle_deg(Ut.col(0), Ug);
    a.stomach = principal_angle_deg(Ut.col(1), Ug);
    a.first = principal_angle_deg(Ug.col(0), Ut);
    a.both_gradient = principal_angle_deg(truth, G);
    a.first_gradient = principal_angle_deg(G.col(0), truth);
    MESSAGE("as vertex displacements: components 1-2 vs the generator's chest and stomach directions " << a.both << " deg (chest " << a.chest
            << ", stomach " << a.stomach << "), component 1 vs their plane " << a.first << " deg; in the gradient domain " << a.both_gradient
            << " deg and " << a.first_gradient << " deg (worst single subject " << worst << " deg)");
    return a;
}

// Issue 4's targets, in one case (the larger corpus is synthesized and learned once per
// process). learn rotates its principal components so that components 1-2 span the chest and
// stomach directions (docs/learn.md, "Components 1-2"). Plain PCA on this corpus: 7.0 deg as
// displacements, 11.9 deg in the gradient domain; on the 8-subject corpus 31 and 42 deg,
// because the held full inhales and exhales (up to 3 L) scale the subjects' small differences of
// the deep-breath direction above the chest/stomach contrast (the skipped diagnostic case below).
TEST_CASE("synth corpus: the first two learned components span the generator's chest and stomach directions (principal angles <= 10 deg), "
          "the first lies within 10 deg of their plane") {
    const Learned& l = learned_plane();
    REQUIRE(l.report.plane.applied);
    for (uint32_t m = 0; m < 4; ++m)
        MESSAGE("component " << m + 1 << ": variance explained " << l.model.components[m].variance_explained << ", volume correlation "
                             << l.model.components[m].volume_correlation);
    MESSAGE("plane fitted to " << l.report.plane.trials << " trials, types " << l.report.plane.type_min << " .. " << l.report.plane.type_max
                               << "; PCA components 1-2 lie " << l.report.plane.pca_angle_deg << " deg from it");
    const DirectionAngles a = direction_angles(l);
    CHECK(a.both <= 10.0);
    CHECK(a.both_gradient <= 10.0);
    CHECK(a.first <= 10.0);
    CHECK(a.first_gradient <= 10.0);
    CHECK(l.model.components[0].volume_correlation > 0.9f);
    // The components stay orthonormal (the bake and BreathSCAPE take them as a basis).
    const Eigen::MatrixXd G = first_components(l.model, l.model.basis_count);
    const Eigen::MatrixXd I = G.transpose() * G;
    CHECK((I - Eigen::MatrixXd::Identity(I.rows(), I.cols())).cwiseAbs().maxCoeff() < 1e-3);
}

TEST_CASE("synth corpus: recovered trial types match synth's ground truth within 0.05 mean absolute error") {
    const Learned& l = learned();
    SynthCorpus& c = corpus();
    std::map<std::pair<std::string, std::string>, const SynthTrialTruth*> truth;
    for (const SynthTrialTruth& t : c.truth.trials) truth[{t.subject, t.trial}] = &t;
    double err = 0, err_drawn = 0, worst = 0;
    size_t n = 0, unused = 0;
    for (const TrialReport& tr : l.report.trials) {
        const auto it = truth.find({tr.subject, tr.trial});
        REQUIRE(it != truth.end());
        if (!tr.used) {
            ++unused;
            continue;
        }
        REQUIRE(std::isfinite(it->second->s_fit));
        const double e = std::fabs(tr.type_raw - it->second->s_fit);
        err += e;
        err_drawn += std::fabs(tr.type_raw - it->second->s);
        worst = std::max(worst, e);
        ++n;
    }
    REQUIRE(n > 0);
    err /= double(n);
    err_drawn /= double(n);
    MESSAGE("type MAE " << err << " (worst " << worst << ") against the trials' least-squares types, " << err_drawn
                        << " against their drawn types, over " << n << " used trials (" << unused << " not used)");
    // Every breathing trial (normal, chest, stomach) has the scans and volume spread for eq. 7.
    CHECK(n >= size_t(3 * kSubjects));
    CHECK(err <= 0.05);
}

TEST_CASE("synth corpus: the model predicts a held-out subject's breathing from (s, v) within 1.3x the population oracle (the floor of any (s, v) model)") {
    SynthCorpus& c = corpus();
    const std::string held = c.truth.subjects.back().id;
    std::vector<size_t> train, test;
    for (size_t i = 0; i < c.truth.scans.size(); ++i) (c.truth.scans[i].subject == held ? test : train).push_back(i);
    pneuma_test::SubsetSource source(*c.source, train);
    LearnedModel model;
    REQUIRE(learn_model(source, LearnOptions{}, {}, model).ok());
    TemplateMesh mesh = c.source->mesh();
    resolve_anchor(mesh);
    ShapeFitter fitter;
    REQUIRE(fitter.init(mesh, model.beta).ok());
    // The held-out subject's intrinsic shape as the learner defines it (the mean S of its
    // scans), each scan's own part rotations (pose is not what (s, v) predicts), and v
    // against the mean mesh's volume.
    const size_t V = mesh.vertex_count(), F = mesh.triangle_count();
    std::vector<float> D(F * 9, 0.f), mean(V * 3, 0.f);
    std::vector<std::vector<float>> scans(test.size()), poses(test.size());
    std::vector<double> vol(test.size());
    for (size_t k = 0; k < test.size(); ++k) {
        Scan s;
        REQUIRE(c.source->read(test[k], s).ok());
        ScanFit fit;
        fitter.fit(s.vertices.data(), fit);
        for (size_t r = 0; r < F * 9; ++r) D[r] += fit.shape[r] / float(test.size());
        for (size_t r = 0; r < V * 3; ++r) mean[r] += s.vertices[r] / float(test.size());
        vol[k] = fit.volume_l;
        poses[k] = fit.pose;
        scans[k] = std::move(s.vertices);
    }
    const double rest_volume = mesh_volume_l(mesh, mean.data());
    // Compared on the torso (the vertices of chest and stomach triangles), where breathing
    // moves the body, after rigid alignment there: the arms and head carry the generator's
    // random pose drift between scans, which no (s, v) predicts.
    std::vector<uint8_t> torso(V, 0);
    for (size_t t = 0; t < F; ++t)
        if (mesh.region[t] != PN_REGION_NONE)
            for (int k = 0; k < 3; ++k) torso[mesh.triangles[t * 3 + k]] = 1;
    auto torso_rms = [&](const std::vector<double>& a, const std::vector<float>& b) {
        std::vector<double> ta;
        std::vector<float> tb;
        for (size_t i = 0; i < V; ++i)
            if (torso[i])
                for (int k = 0; k < 3; ++k) ta.push_back(a[i * 3 + k]), tb.push_back(b[i * 3 + k]);
        return pneuma_test::aligned_rms(ta, tb);
    };
    const SynthSubjectTruth& st = c.truth.subjects.back();
    // RMS over the held-out scans of the prediction and of the prediction without breathing.
    auto evaluate = [&](const LearnedModel& m, double& rms, double& rms_rest) {
        BreathScape scape;
        REQUIRE(scape.init(m).ok());
        double ss = 0, ss_rest = 0;
        for (size_t k = 0; k < test.size(); ++k) {
            BreathParams p;
            p.s = c.truth.scans[test[k]].s;
            p.v = vol[k] - rest_volume;
            p.gender = st.shape.sex == BodySex::female ? 1.0 : 0.0;
            p.intrinsic_shape = D.data();
            p.pose = poses[k].data();
            p.pose_intensity = 0;
            p.hold_still_parts = false;  // as the generator's scans: breathing moves the whole body
            std::vector<double> x;
            scape.reconstruct(p, x);
            const double e = torso_rms(x, scans[k]);
            p.v = 0;
            p.s = 0.5;
            scape.reconstruct(p, x);
            const double e0 = torso_rms(x, scans[k]);
            ss += e * e;
            ss_rest += e0 * e0;
        }
        rms = std::sqrt(ss / test.size()), rms_rest = std::sqrt(ss_rest / test.size());
    };
    double rms = 0, rms_rest = 0;
    evaluate(model, rms, rms_rest);
    // Oracles with the ground truth: the same intrinsic shape D and the scan's own part
    // rotations, plus the generator's breathing change at the scan's drawn (s, v) without drift
    // or noise, S(breathe(s, v)) - S(rest): averaged over the training subjects (the population
    // oracle, the best any (s, v) model of the population can do) or the held-out subject's own
    // (its floor: registration noise and pose drift only). Each is centred on the mean over the
    // held-out scans, as D is.
    auto oracle = [&](const std::vector<const SynthSubjectTruth*>& subjects) {
        const size_t R = F * 9;
        // dS[k]: the mean over `subjects` of the change at scan k's (s, v). Two threads, each
        // summing its own subjects; the sums are added in a fixed order.
        auto accumulate = [&](size_t from, size_t to, std::vector<std::vector<double>>& dS) {
            dS.assign(test.size(), std::vector<double>(R, 0.0));
            for (size_t j = from; j < to; ++j) {
                const ShapedBody body = make_body(default_template(), subjects[j]->shape);
                const Breather br(default_template(), body, subjects[j]->traits);
                ScanFit rest;
                const std::vector<float> x0 = to_floats(body.positions);
                fitter.fit(x0.data(), rest);
                for (size_t k = 0; k < test.size(); ++k) {
                    BreathTarget t;
                    t.v_l = c.truth.scans[test[k]].v_l;
                    t.s = c.truth.scans[test[k]].s;
                    t.seed = 0;
                    const std::vector<float> x = to_floats(br.breathe(t).positions);
                    ScanFit moved;
                    fitter.fit(x.data(), moved);
                    for (size_t r = 0; r < R; ++r) dS[k][r] += (double(moved.shape[r]) - rest.shape[r]) / double(subjects.size());
                }
            }
        };
        std::vector<std::vector<double>> dS, dS2;
        const size_t half = subjects.size() / 2;
        std::thread worker(accumulate, half, subjects.size(), std::ref(dS2));
        accumulate(0, half, dS);
        worker.join();
        std::vector<double> mean_dS(R, 0.0);
        for (size_t k = 0; k < test.size(); ++k)
            for (size_t r = 0; r < R; ++r) {
                dS[k][r] += dS2[k][r];
                mean_dS[r] += dS[k][r] / double(test.size());
            }
        PoissonSolver poisson;
        REQUIRE(poisson.init(mesh).ok());
        double ss = 0;
        for (size_t k = 0; k < test.size(); ++k) {
            ScanFit pred;
            pred.pose = poses[k];
            pred.shape.resize(R);
            for (size_t r = 0; r < R; ++r) pred.shape[r] = float(D[r] + dS[k][r] - mean_dS[r]);
            const std::vector<double> g = posed_gradients(mesh, pred);
            std::vector<double> x(V * 3);
            poisson.solve(g.data(), x.data());
            const double e = torso_rms(x, scans[k]);
            ss += e * e;
        }
        return std::sqrt(ss / test.size());
    };
    std::vector<const SynthSubjectTruth*> population;
    for (const SynthSubjectTruth& sj : c.truth.subjects)
        if (sj.id != held) population.push_back(&sj);
    const double rms_population = oracle(population), rms_own = oracle({&st});
    MESSAGE("oracles on the same scans: population-mean generator fields at (s, v) " << rms_population * 1e3
            << " mm; the subject's own generator fields " << rms_own * 1e3 << " mm; learned / population oracle "
            << rms / rms_population);
    // The floor of any population (s, v) model is the population oracle above: registration
    // noise and pose drift (the subject's own generator fields leave those alone) plus the
    // breathing synth draws for each subject (its fields follow its body, pump/bucket and belly
    // traits, breathing pose), which no (s, v) model of the population can know. 1 mm is the
    // registration noise alone, kept as a stated bound.
    const double noise = st.traits.noise_mm * 1e-3;  // RMS length of synth's registration noise
    MESSAGE("held-out prediction RMS on the torso " << rms * 1e3 << " mm over " << test.size() << " scans; registration noise "
                                                   << noise * 1e3 << " mm; without breathing " << rms_rest * 1e3 << " mm");
    CHECK(rms_own < rms_population);
    CHECK(rms <= 1.3 * rms_population);  // measured 1.03 (seed 11; 1.01 before the stomach trials spread), 1.17 (12), 1.20 (13)
    CHECK(rms < 2.0 * noise);
    CHECK(rms < 0.5 * rms_rest);
}

TEST_CASE("synth corpus: the same corpus gives the same model bytes, whatever the thread count") {
    // The first four subjects (half the learning time of the whole corpus, twice over).
    SynthCorpus& c = corpus();
    std::vector<size_t> first;
    for (size_t i = 0; i < c.truth.scans.size(); ++i)
        if (c.subject_index[c.truth.scans[i].subject] < 4) first.push_back(i);
    pneuma_test::SubsetSource source(*c.source, first);
    LearnOptions two, one;
    two.threads = 2;
    one.threads = 1;
    LearnedModel m2, m1;
    REQUIRE(learn_model(source, two, {}, m2).ok());
    REQUIRE(learn_model(source, one, {}, m1).ok());
    std::vector<uint8_t> a, b;
    REQUIRE(write_model(m2, a).ok());
    REQUIRE(write_model(m1, b).ok());
    CHECK(a.size() > 1000000);
    CHECK(a == b);
}

namespace {
// The largest principal angle between the corpus-mean generator plane and the top two
// principal components of residuals X (columns = scans, already centred per subject).
double top2_angle(const Eigen::MatrixXf& X, const Eigen::MatrixXd& plane, std::string& shares) {
    const Eigen::MatrixXd Gm = (X.transpose() * X).cast<double>();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Gm);
    const Eigen::Index n = Gm.rows();
    const double total = es.eigenvalues().sum();
    Eigen::MatrixXd U(X.rows(), 2);
    shares.clear();
    for (int k = 0; k < 4; ++k) shares += " " + std::to_string(es.eigenvalues()[n - 1 - k] / total);
    for (int k = 0; k < 2; ++k) U.col(k) = X.cast<double>() * es.eigenvectors().col(n - 1 - k);
    return principal_angle_deg(plane, U);
}
}  // namespace

// Diagnostic (not run by CTest; run it with --no-skip): PCA of the corpus's breathing
// residuals regenerated from the ground truth without drift and registration noise, to tell
// the causes of the two-component angle apart: the generator's breathing itself (subject
// fields and breathing pose, exact), the same without the breathing pose, and the subjects'
// own per-litre directions linearly (v (s C_j + (1 - s) St_j)).
TEST_CASE("synth corpus diagnostic: PCA of noise-free regenerated residuals vs the generator's plane" * doctest::skip()) {
    const Learned& l = learned();
    SynthCorpus& c = corpus();
    const TemplateMesh& mesh = c.source->mesh();
    ShapeFitter fitter;
    REQUIRE(fitter.init(mesh, l.model.beta).ok());
    const Eigen::MatrixXd G = first_components(l.model, 2);
    double w = 0;
    Eigen::MatrixXd each_pose, each_np;
    const Eigen::MatrixXd plane = generator_directions(c, l.model, G, &w, true, &each_pose);
    const Eigen::MatrixXd plane_np = generator_directions(c, l.model, G, &w, false, &each_np);
    const size_t R = mesh.triangle_count() * 9, N = c.truth.scans.size();
    Eigen::MatrixXf Xp(R, N), Xn(R, N), Xl(R, N), Xt = Eigen::MatrixXf::Zero(R, N);
    for (size_t j = 0; j < c.truth.subjects.size(); ++j) {
        const SynthSubjectTruth& st = c.truth.subjects[j];
        const ShapedBody body = make_body(default_template(), st.shape);
        const Breather br(default_template(), body, st.traits);
        ScanFit rest;
        const std::vector<float> x0 = to_floats(body.positions);
        fitter.fit(x0.data(), rest);
        std::vector<size_t> mine;
        for (size_t i = 0; i < N; ++i)
            if (c.truth.scans[i].subject == st.id) mine.push_back(i);
        for (size_t i : mine) {
            const SynthScanTruth& sc = c.truth.scans[i];
            for (int pose = 0; pose < 2; ++pose) {
                BreathTarget t;
                t.v_l = sc.v_l;
                t.s = sc.s;
                t.seed = 0;
                t.pose = pose == 1;
                const std::vector<float> x = to_floats(br.breathe(t).positions);
                ScanFit moved;
                fitter.fit(x.data(), moved);
                for (size_t r = 0; r < R; ++r) (pose ? Xp : Xn)(r, i) = moved.shape[r] - rest.shape[r];
            }
            for (size_t r = 0; r < R; ++r)
                Xl(r, i) = float(sc.v_l * (sc.s * each_pose(r, 2 * j) + (1 - sc.s) * each_pose(r, 2 * j + 1)));
        }
        for (Eigen::MatrixXf* X : {&Xp, &Xn, &Xl}) {
            Eigen::VectorXf mean = Eigen::VectorXf::Zero(R);
            for (size_t i : mine) mean += X->col(i) / float(mine.size());
            for (size_t i : mine) X->col(i) -= mean;
        }
        // The same without the held maximum inhales and exhales (tidal trials only).
        std::vector<size_t> tidal;
        for (size_t i : mine)
            if (c.truth.scans[i].trial.rfind("full_", 0) != 0) tidal.push_back(i);
        Eigen::VectorXf mean = Eigen::VectorXf::Zero(R);
        for (size_t i : tidal) mean += Xl.col(i) / float(tidal.size());  // Xl is centred on all scans; recentre
        for (size_t i : tidal) Xt.col(i) = Xl.col(i) - mean;
    }
    {
        // Diagnostics: the same without the breathing pose, and how far the subjects' own
        // directions spread (singular values of the 2 x subjects unit directions).
        const Eigen::MatrixXd G8 = first_components(l.model, 8);
        Eigen::MatrixXd each = each_np;
        const Eigen::MatrixXd& no_pose = plane_np;
        const Eigen::MatrixXd& truth = plane;
        for (Eigen::Index k = 0; k < each.cols(); ++k) each.col(k).normalize();
        const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(each).singularValues();
        std::string spread;
        for (Eigen::Index k = 0; k < std::min<Eigen::Index>(6, sv.size()); ++k) spread += " " + std::to_string(sv[k] * sv[k] / each.cols());
        MESSAGE("without the breathing pose: " << principal_angle_deg(no_pose, G) << " deg (chest " << principal_angle_deg(no_pose.col(0), G)
                << ", stomach " << principal_angle_deg(no_pose.col(1), G) << "; vs 1-8 " << principal_angle_deg(no_pose, G8)
                << "); with vs without pose: chest " << principal_angle_deg(truth.col(0), no_pose.col(0)) << ", stomach "
                << principal_angle_deg(truth.col(1), no_pose.col(1)) << " deg; per-subject unit directions, energy share of the top singular values:"
                << spread << "; span(1-2) of them vs the corpus-mean plane " << [&] {
                       const Eigen::MatrixXd U = Eigen::JacobiSVD<Eigen::MatrixXd>(each, Eigen::ComputeThinU).matrixU().leftCols(2);
                       return principal_angle_deg(U, no_pose);
                   }() << " deg");
    }
    {
        const Eigen::MatrixXd G8 = first_components(l.model, 8);
        const Eigen::MatrixXd& truth = plane;
        const Eigen::MatrixXd& np = plane_np;
        const Eigen::MatrixXd T[2] = {truth, np};
        for (uint32_t m = 0; m < 8; ++m) {
            std::string cs;
            for (int a = 0; a < 2; ++a)
                for (int k = 0; k < 2; ++k) {
                    const double cth = G8.col(m).dot(T[a].col(k)) / (G8.col(m).norm() * T[a].col(k).norm());
                    cs += " " + std::to_string(cth * cth);
                }
            MESSAGE("comp " << m + 1 << " var " << l.model.components[m].variance_explained << " volcorr " << l.model.components[m].volume_correlation
                            << " cos2 chest,stomach (pose) chest,stomach (no pose):" << cs);
        }
        const double cth = truth.col(0).dot(truth.col(1)) / (truth.col(0).norm() * truth.col(1).norm());
        MESSAGE("chest vs stomach cos " << cth << " norms " << truth.col(0).norm() << " " << truth.col(1).norm());
    }
    std::string sh;
    {
        const Eigen::MatrixXd Gm = (Xp.transpose() * Xp).cast<double>();
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Gm);
        const Eigen::Index n = Gm.rows();
        Eigen::MatrixXd U(R, 2);
        for (int k = 0; k < 2; ++k) U.col(k) = Xp.cast<double>() * es.eigenvectors().col(n - 1 - k);
        MESSAGE("learned components 1-2 vs the noise-free generator residuals' top-2 PCA: " << principal_angle_deg(U, G) << " deg");
    }
    double a = top2_angle(Xp, plane, sh);
    MESSAGE("noise-free generator residuals (with breathing pose): top-2 PCA vs plane " << a << " deg; eigenvalue shares" << sh);
    a = top2_angle(Xn, plane_np, sh);
    MESSAGE("noise-free, without breathing pose: " << a << " deg vs the no-pose plane; shares" << sh);
    a = top2_angle(Xl, plane, sh);
    MESSAGE("subject-linear v (s C_j + (1-s) St_j): " << a << " deg; shares" << sh);
    a = top2_angle(Xt, plane, sh);
    MESSAGE("subject-linear, tidal trials only (no full inhales / exhales): " << a << " deg; shares" << sh);
}
