// TEST FIXTURE: see corpus_fixture.hpp.
#include "corpus_fixture.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "pneuma/baker/io.hpp"
#include "pneuma/baker/mesh_io.hpp"

namespace pneuma_test {
namespace {

using pneuma::baker::Sex;
using pneuma::baker::Status;

// splitmix64: the same numbers on every platform and standard library.
struct Rng {
    uint64_t s;
    explicit Rng(uint64_t seed) : s(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
    uint64_t next() {
        uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    double normal() {  // Box-Muller
        const double u1 = std::max(uniform(), 1e-300), u2 = uniform();
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
    }
};

constexpr double kHeight = 1.7;
constexpr double kStomach[2] = {0.98, 1.20};
constexpr double kChest[2] = {1.20, 1.42};
constexpr double kBelly[2] = {0.88, 1.12};

double radius(double y) {
    static const double knots[][2] = {{0.0, 0.09}, {0.1, 0.12}, {0.85, 0.14}, {1.0, 0.15}, {1.2, 0.15},
                                      {1.42, 0.16}, {1.5, 0.07}, {1.58, 0.1}, {1.7, 0.08}};
    for (size_t k = 0; k + 1 < sizeof(knots) / sizeof(knots[0]); ++k)
        if (y <= knots[k + 1][0]) {
            double u = (y - knots[k][0]) / (knots[k + 1][0] - knots[k][0]);
            u = std::clamp(u, 0.0, 1.0);
            u = u * u * (3 - 2 * u);
            return knots[k][1] + u * (knots[k + 1][1] - knots[k][1]);
        }
    return 0.08;
}

double bump(double y, const double band[2]) {
    if (y <= band[0] || y >= band[1]) return 0;
    const double s = std::sin(M_PI * (y - band[0]) / (band[1] - band[0]));
    return s * s;
}

// Radial, front-weighted field over a band of heights (zero at the caps' centres).
void band_field(const pneuma::baker::TemplateMesh& m, const double band[2], std::vector<float>& out) {
    const size_t V = m.vertex_count();
    out.assign(V * 3, 0.f);
    for (size_t i = 0; i < V; ++i) {
        const double x = m.vertices[i * 3], y = m.vertices[i * 3 + 1], z = m.vertices[i * 3 + 2];
        const double r = std::sqrt(x * x + z * z);
        if (r < 1e-9) continue;
        const double w = bump(y, band) * (0.65 + 0.35 * z / r);
        out[i * 3] = float(w * x / r);
        out[i * 3 + 2] = float(w * z / r);
    }
}

double volume_with(const pneuma::baker::TemplateMesh& m, const std::vector<float>& base, const std::vector<float>& field, double a) {
    std::vector<float> x(base.size());
    for (size_t i = 0; i < x.size(); ++i) x[i] = float(base[i] + a * field[i]);
    return pneuma::baker::mesh_volume_l(m, x.data());
}

}  // namespace

FixtureCorpus::FixtureCorpus(const FixtureOptions& o) : opt_(o) {
    using pneuma::baker::TemplateMesh;
    TemplateMesh& m = mesh_;
    const uint32_t K = o.rings, A = o.ring_vertices;
    const double y0 = 0.02, y1 = kHeight - 0.02;
    for (uint32_t k = 0; k < K; ++k) {
        const double y = y0 + (y1 - y0) * k / (K - 1), r = radius(y);
        for (uint32_t a = 0; a < A; ++a) {
            const double th = 2 * M_PI * a / A;
            m.vertices.insert(m.vertices.end(), {float(r * std::sin(th)), float(y), float(r * std::cos(th))});
        }
    }
    const uint32_t bottom = K * A, top = K * A + 1;
    m.vertices.insert(m.vertices.end(), {0.f, 0.f, 0.f, 0.f, float(kHeight), 0.f});
    auto at = [&](uint32_t k, uint32_t a) { return k * A + a % A; };
    for (uint32_t k = 0; k + 1 < K; ++k)
        for (uint32_t a = 0; a < A; ++a) {
            m.triangles.insert(m.triangles.end(), {at(k, a), at(k, a + 1), at(k + 1, a + 1)});
            m.triangles.insert(m.triangles.end(), {at(k, a), at(k + 1, a + 1), at(k + 1, a)});
        }
    for (uint32_t a = 0; a < A; ++a) {
        m.triangles.insert(m.triangles.end(), {bottom, at(0, a + 1), at(0, a)});
        m.triangles.insert(m.triangles.end(), {top, at(K - 1, a), at(K - 1, a + 1)});
    }
    m.part_names = {"foot", "legs", "pelvis", "stomach", "chest", "head"};
    const size_t F = m.triangle_count();
    for (size_t t = 0; t < F; ++t) {
        double y = 0;
        for (int c = 0; c < 3; ++c) y += m.vertices[m.triangles[t * 3 + c] * 3 + 1] / 3.0;
        const uint8_t p = y < 0.1 ? 0 : y < 0.85 ? 1 : y < kStomach[0] ? 2 : y < kStomach[1] ? 3 : y < kChest[1] ? 4 : 5;
        m.part.push_back(p);
        m.region.push_back(p == 4 ? PN_REGION_CHEST : p == 3 ? PN_REGION_STOMACH : PN_REGION_NONE);
    }
    // One litre per unit on the template (central difference of the enclosed volume).
    band_field(m, kChest, truth_.chest_field);
    band_field(m, kStomach, truth_.stomach_field);
    band_field(m, kBelly, belly_field_);
    for (std::vector<float>* f : {&truth_.chest_field, &truth_.stomach_field}) {
        const double h = 1e-3;
        const double dv = (volume_with(m, m.vertices, *f, h) - volume_with(m, m.vertices, *f, -h)) / (2 * h);
        for (float& x : *f) x = float(x / dv);
    }

    Rng rng(o.seed);
    static const char* names[] = {"normal", "chest", "stomach", "free", "deep", "shallow"};
    for (uint32_t j = 0; j < o.subjects; ++j) {
        truth_.subject_sex.push_back(j % 2 ? Sex::female : Sex::male);
        truth_.subject_width.push_back((float)rng.uniform(0.9, 1.1));
        truth_.subject_height.push_back((float)rng.uniform(0.95, 1.05));
        truth_.subject_belly.push_back((float)rng.uniform(0.0, 0.012));
        for (uint32_t t = 0; t < o.trials_per_subject; ++t) {
            FixtureTrial tr;
            tr.subject = j;
            tr.name = t < 6 ? names[t] : "trial" + std::to_string(t);
            // Types spread over [0.05, 0.95]: trial kinds cover thirds of the range.
            const double lo = t % 3 == 0 ? 0.35 : t % 3 == 1 ? 0.65 : 0.05;
            tr.type = (float)rng.uniform(lo, lo + 0.3);
            const double vlo = -rng.uniform(0.3, 0.7), vhi = rng.uniform(1.0, 2.0);
            for (uint32_t k = 0; k < o.scans_per_trial; ++k) {
                const double u = o.scans_per_trial > 1 ? double(k) / (o.scans_per_trial - 1) : 0.5;
                tr.amplitude.push_back((float)(vlo + (vhi - vlo) * u + rng.uniform(-0.05, 0.05)));
                scans_.push_back({(uint32_t)truth_.trials.size(), k});
            }
            truth_.trials.push_back(std::move(tr));
        }
    }
}

void FixtureCorpus::rest_positions(uint32_t j, std::vector<float>& out) const {
    const size_t V = mesh_.vertex_count();
    out.resize(V * 3);
    const double sw = truth_.subject_width[j], sh = truth_.subject_height[j], belly = truth_.subject_belly[j];
    for (size_t i = 0; i < V; ++i) {
        out[i * 3 + 0] = float(sw * (mesh_.vertices[i * 3 + 0] + belly * belly_field_[i * 3 + 0]));
        out[i * 3 + 1] = float(sh * mesh_.vertices[i * 3 + 1]);
        out[i * 3 + 2] = float(sw * (mesh_.vertices[i * 3 + 2] + belly * belly_field_[i * 3 + 2]));
    }
}

void FixtureCorpus::positions(size_t index, bool noise, std::vector<float>& out) const {
    const ScanRef& ref = scans_[index];
    const FixtureTrial& tr = truth_.trials[ref.trial];
    const uint32_t j = tr.subject;
    const size_t V = mesh_.vertex_count();
    const double sw = truth_.subject_width[j], sh = truth_.subject_height[j], belly = truth_.subject_belly[j];
    const double a = tr.amplitude[ref.k], s = tr.type;
    Rng rng(uint64_t(opt_.seed) * 1000003ull + index + 17);
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d shift = Eigen::Vector3d::Zero();
    if (noise) {
        Eigen::Vector3d axis(rng.normal(), rng.normal(), rng.normal());
        axis.normalize();
        const double ang = rng.uniform(-1, 1) * opt_.pose_noise_deg * M_PI / 180.0;
        R = Eigen::AngleAxisd(ang, axis).toRotationMatrix();
        for (int c = 0; c < 3; ++c) shift[c] = rng.uniform(-1, 1) * opt_.translation_noise_m;
    }
    out.resize(V * 3);
    for (size_t i = 0; i < V; ++i) {
        double p[3];
        for (int c = 0; c < 3; ++c)
            p[c] = mesh_.vertices[i * 3 + c] + belly * belly_field_[i * 3 + c] +
                   a * (s * truth_.chest_field[i * 3 + c] + (1 - s) * truth_.stomach_field[i * 3 + c]);
        Eigen::Vector3d x(sw * p[0], sh * p[1], sw * p[2]);
        x = R * x + shift;
        for (int c = 0; c < 3; ++c) out[i * 3 + c] = float(x[c] + (noise ? rng.normal() * opt_.noise_mm * 1e-3 : 0.0));
    }
}

Status FixtureCorpus::read(size_t index, pneuma::baker::Scan& out) {
    if (index >= scans_.size()) return Status::error("fixture: scan index out of range");
    const FixtureTrial& tr = truth_.trials[scans_[index].trial];
    out.subject = "s" + std::to_string(100 + tr.subject);
    out.sex = truth_.subject_sex[tr.subject];
    out.trial = tr.name;
    positions(index, true, out.vertices);
    return {};
}

Status FixtureCorpus::write(const std::string& dir, const std::vector<bool>& keep) const {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(fs::path(dir) / "scans", ec);
    if (ec) return Status::error(dir + ": " + ec.message());
    std::vector<pneuma::baker::CorpusEntry> entries;
    std::vector<float> x;
    pneuma::baker::Scan scan;
    for (size_t i = 0; i < scans_.size(); ++i) {
        if (!keep.empty() && !keep[i]) continue;
        FixtureCorpus& self = const_cast<FixtureCorpus&>(*this);
        if (Status s = self.read(i, scan); !s) return s;
        pneuma::baker::CorpusEntry e;
        e.file = "scans/" + scan.subject + "_" + scan.trial + "_" + std::to_string(scans_[i].k) + ".ply";
        e.subject = scan.subject;
        e.trial = scan.trial;
        e.sex = scan.sex;
        if (Status s = pneuma::baker::write_ply(dir + "/" + e.file, scan.vertices, {}); !s) return s;
        entries.push_back(std::move(e));
    }
    nlohmann::json gt;
    gt["note"] = "test fixture ground truth; pneuma-bake learn never reads this file";
    gt["noise_mm"] = opt_.noise_mm;
    for (const FixtureTrial& t : truth_.trials)
        gt["trials"].push_back({{"subject", "s" + std::to_string(100 + t.subject)}, {"trial", t.name}, {"type", t.type}, {"amplitude_l", t.amplitude}});
    if (Status s = pneuma::baker::write_file_atomic(dir + "/ground_truth.json", gt.dump(1)); !s) return s;
    return pneuma::baker::write_corpus_manifest(dir, mesh_, entries);
}

double aligned_rms(const std::vector<double>& a, const std::vector<float>& b) {
    const size_t V = a.size() / 3;
    Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < V; ++i) {
        ca += Eigen::Vector3d(a[i * 3], a[i * 3 + 1], a[i * 3 + 2]);
        cb += Eigen::Vector3d(b[i * 3], b[i * 3 + 1], b[i * 3 + 2]);
    }
    ca /= double(V);
    cb /= double(V);
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < V; ++i)
        H += (Eigen::Vector3d(a[i * 3], a[i * 3 + 1], a[i * 3 + 2]) - ca) * (Eigen::Vector3d(b[i * 3], b[i * 3 + 1], b[i * 3 + 2]) - cb).transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();
    double ss = 0;
    for (size_t i = 0; i < V; ++i) {
        const Eigen::Vector3d p = R * (Eigen::Vector3d(a[i * 3], a[i * 3 + 1], a[i * 3 + 2]) - ca) + cb;
        ss += (p - Eigen::Vector3d(b[i * 3], b[i * 3 + 1], b[i * 3 + 2])).squaredNorm();
    }
    return std::sqrt(ss / double(V));
}

}  // namespace pneuma_test
