// The learning pipeline of the paper's sections 4-6 (docs/learn.md):
//   per scan    part rotations r, shape gradients S (eq. 5), volume
//   per subject D_j = mean S, B_ij = S_ij - D_j, a_j = mean r, c_ij = r_ij - a_j, v_ij
//   statistics  PCA of B (Gram matrix, M components), PCA of c (N components)
//   model       eq. 7 per trial, breathing type per trial, ten bins, w_m(s, v) (eq. 8),
//               per-gender pose regression E(g, v) (eqs. 9-10).
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <future>
#include <map>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include "pneuma/baker/breathscape.hpp"
#include "pneuma/baker/learn.hpp"
#include "pneuma/baker/training_report.hpp"

namespace pneuma::baker {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
    const size_t n = a.size();
    if (n < 2) return 0;
    double ma = 0, mb = 0;
    for (size_t i = 0; i < n; ++i) ma += a[i], mb += b[i];
    ma /= n, mb /= n;
    double sab = 0, saa = 0, sbb = 0;
    for (size_t i = 0; i < n; ++i) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

// Least squares y ~ c0 + c1 v; returns false when v has no spread.
bool fit_line(const std::vector<double>& v, const double* y, size_t stride, double& c0, double& c1) {
    const size_t n = v.size();
    double mv = 0, my = 0;
    for (size_t i = 0; i < n; ++i) mv += v[i], my += y[i * stride];
    mv /= n, my /= n;
    double svv = 0, svy = 0;
    for (size_t i = 0; i < n; ++i) {
        svv += (v[i] - mv) * (v[i] - mv);
        svy += (v[i] - mv) * (y[i * stride] - my);
    }
    if (!(svv > 1e-12)) return false;
    c1 = svy / svv;
    c0 = my - c1 * mv;
    return true;
}

struct Cancelled {};

// ---- Components 1-2: the chest and stomach directions ------------------------------------
// The paper reads its first two principal components as chest and stomach motion (section 5.1,
// figure 8). PCA orders directions by variance only: when held full inhales and exhales
// (3 L, 8 times a tidal breath) are in the corpus, the small differences between subjects'
// deep-breath shapes outweigh the chest-versus-stomach contrast of the tidal trials, and
// component 2 mixes the stomach with them. Here the M principal components are rotated (their
// span, the paper's, is kept) so that components 1-2 span the chest and stomach directions
// fitted to the data: a scan of a used trial of type s (section 6.2) at volume v is
// v (s c + (1 - s) d) from its subject's mean, and c, d (chest and stomach change per litre, in
// the components' coefficients) are the least-squares solution C^T X (X^T X)^-1 over those
// scans, with C the scans' coefficients and X_i = v_i (s, 1 - s) centred per subject (no
// per-trial intercept: at equal volume a subject's trials differ only by their type; per-trial
// intercepts gave 30% larger angles to synth's directions). Components 1-2: an orthonormal
// basis of span(c, d), ordered by variance within it; 3..M: the principal directions of the
// coefficients off that plane. Eq. 7 is then refitted on the rotated coefficients; the types
// (from predicted shapes, which a rotation within the span leaves as they are) are kept.
struct PlaneResult {
    bool rotated = false;
    PlaneReport report;
};

PlaneResult chest_stomach_plane(const std::vector<double>& v, const std::vector<std::vector<uint32_t>>& trial_scans,
                                const std::vector<TrialReport>& trials, const std::vector<uint32_t>& subject_of, uint32_t M,
                                double total_variance, std::vector<double>& coef, Eigen::MatrixXf& G) {
    const Eigen::Index N = (Eigen::Index)v.size(), Mi = (Eigen::Index)M;
    PlaneResult out;
    PlaneReport& pr = out.report;
    Eigen::MatrixXd X = Eigen::MatrixXd::Zero(N, 2);
    std::vector<bool> in(N, false);
    pr.type_min = 1, pr.type_max = 0;
    for (size_t t = 0; t < trials.size(); ++t) {
        if (!trials[t].used) continue;
        const double s = trials[t].type;
        for (uint32_t i : trial_scans[t]) X(i, 0) = v[i] * s, X(i, 1) = v[i] * (1 - s), in[i] = true;
        pr.trials++;
        pr.type_min = std::min(pr.type_min, (float)s);
        pr.type_max = std::max(pr.type_max, (float)s);
    }
    {
        // Centred per subject over its used scans (the coefficients are centred per subject:
        // with the regressors centred the same way, their mean over those scans drops out).
        std::vector<std::array<double, 3>> acc(*std::max_element(subject_of.begin(), subject_of.end()) + 1, {0, 0, 0});
        for (Eigen::Index i = 0; i < N; ++i)
            if (in[i]) {
                auto& a = acc[subject_of[i]];
                a[0] += X(i, 0), a[1] += X(i, 1), a[2] += 1;
            }
        for (Eigen::Index i = 0; i < N; ++i)
            if (in[i]) {
                const auto& a = acc[subject_of[i]];
                X(i, 0) -= a[0] / a[2], X(i, 1) -= a[1] / a[2];
            }
    }
    const Eigen::Matrix2d A = X.transpose() * X;
    if (pr.trials < 2 || pr.type_max - pr.type_min < 0.2f || !(A.determinant() > 1e-6 * A.trace() * A.trace())) {
        pr.note = "the used trials' types do not spread enough to tell chest from stomach (" + std::to_string(pr.trials) +
                  " trials, types " + std::to_string(pr.type_min) + ".." + std::to_string(pr.type_max) + ")";
        return out;
    }
    const Eigen::MatrixXd C = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(coef.data(), N, Mi);
    const Eigen::MatrixXd CD = C.transpose() * X * A.inverse();  // M x 2: chest (s = 1) and stomach (s = 0) per litre
    const double nc = CD.col(0).norm(), nd = CD.col(1).norm();
    if (!(nc > 0) || !(nd > 0)) {
        pr.note = "the fitted chest or stomach direction is zero";
        return out;
    }
    constexpr double kDeg = 180.0 / 3.14159265358979323846;
    pr.chest_stomach_angle_deg = (float)(std::acos(std::clamp(CD.col(0).dot(CD.col(1)) / (nc * nd), -1.0, 1.0)) * kDeg);
    Eigen::MatrixXd E(Mi, 2);
    E.col(0) = CD.col(0) / nc;
    E.col(1) = CD.col(1) - E.col(0).dot(CD.col(1)) * E.col(0);
    if (!(E.col(1).norm() > 1e-3 * nd)) {
        pr.note = "the fitted chest and stomach directions are parallel";
        return out;
    }
    E.col(1).normalize();
    const Eigen::MatrixXd CC = C.transpose() * C;  // M x M (diagonal: the eigenvalues, for principal components)
    {
        // Ordered by variance within the plane.
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> e2(E.transpose() * CC * E);
        Eigen::Matrix2d Q2;
        Q2.col(0) = e2.eigenvectors().col(1);
        Q2.col(1) = e2.eigenvectors().col(0);
        E = E * Q2;
    }
    // The rest: principal directions of the coefficients off the plane.
    Eigen::MatrixXd Q(Mi, Mi);
    Q.leftCols(2) = E;
    if (M > 2) {
        const Eigen::MatrixXd P = Eigen::MatrixXd::Identity(Mi, Mi) - E * E.transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(P * CC * P);
        if (es.info() != Eigen::Success) {
            pr.note = "the rotation off the plane did not converge";
            return out;
        }
        for (Eigen::Index m = 0; m < Mi - 2; ++m) Q.col(2 + m) = es.eigenvectors().col(Mi - 1 - m);
    }
    // Report: the plane against principal components 1-2, and the variance each pair holds.
    {
        const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(E.topRows(2)).singularValues();
        pr.pca_angle_deg = (float)(std::acos(std::clamp(sv.minCoeff(), 0.0, 1.0)) * kDeg);
        pr.pca_variance_explained = (float)((CC(0, 0) + CC(1, 1)) / total_variance);
        pr.variance_explained = (float)((E.transpose() * CC * E).trace() / total_variance);
    }
    // Rotate: coefficients C Q, components G Q, each signed so that inhaling raises it.
    Eigen::MatrixXd Cn = C * Q;
    for (Eigen::Index m = 0; m < Mi; ++m) {
        std::vector<double> b(Cn.col(m).data(), Cn.col(m).data() + N);
        if (correlation(b, v) < 0) Cn.col(m) = -Cn.col(m), Q.col(m) = -Q.col(m);
    }
    for (Eigen::Index i = 0; i < N; ++i)
        for (Eigen::Index m = 0; m < Mi; ++m) coef[i * M + m] = Cn(i, m);
    G = (G.cast<double>() * Q).cast<float>();
    pr.applied = true;
    out.rotated = true;
    return out;
}

// The shape matrix (one column of 9F floats per scan): in memory when it fits the budget,
// otherwise in a temporary file mapped into memory, so that the operating system pages it in
// and out. Every pass over it (the in-place B = S - D, the Gram matrix by row chunks, G = B U)
// reads it once, front to back within each column, so paging costs one read of the file per
// pass rather than thrashing.
class ShapeMatrix {
public:
    ShapeMatrix() = default;
    ShapeMatrix(const ShapeMatrix&) = delete;
    ShapeMatrix& operator=(const ShapeMatrix&) = delete;
    ~ShapeMatrix() {
        if (map_) munmap(map_, bytes_);
    }
    Status init(uint64_t bytes, uint64_t budget, const std::string& dir) {
        bytes_ = bytes;
        if (bytes <= budget) {
            memory_.assign(bytes / sizeof(float), 0.f);
            return {};
        }
        std::string path = (dir.empty() ? std::filesystem::temp_directory_path().string() : dir) + "/pneuma-learn-XXXXXX";
        const int fd = mkstemp(path.data());
        if (fd < 0) return Status::error("learn: the shape matrix (" + std::to_string(bytes >> 20) + " MiB) exceeds the memory budget and no temporary file can be made in '" + path + "': " + std::strerror(errno));
        unlink(path.c_str());  // gone when the mapping and descriptor close, whatever happens
        if (ftruncate(fd, (off_t)bytes) != 0) {
            const std::string why = std::strerror(errno);
            close(fd);
            return Status::error("learn: cannot size the temporary shape matrix file in '" + path + "' to " + std::to_string(bytes >> 20) + " MiB: " + why);
        }
        void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
        close(fd);
        if (p == MAP_FAILED) return Status::error(std::string("learn: cannot map the temporary shape matrix file: ") + std::strerror(errno));
        map_ = p;
        return {};
    }
    float* data() { return map_ ? (float*)map_ : memory_.data(); }
    bool spilled() const { return map_ != nullptr; }

private:
    std::vector<float> memory_;
    void* map_ = nullptr;
    uint64_t bytes_ = 0;
};

}  // namespace

Status learn_model(ScanSource& source, const LearnOptions& opt, const Progress& progress, LearnedModel& model,
                   LearnReport* report_out) {
    const auto t_start = Clock::now();
    LearnReport rep;
    TemplateMesh mesh = source.mesh();
    if (Status s = validate_template(mesh, "template"); !s) return s;
    resolve_anchor(mesh);
    const size_t V = mesh.vertex_count(), F = mesh.triangle_count(), P = mesh.part_names.size(), N = source.scan_count();
    const size_t R = F * 9;  // rows of the S matrix
    if (N < 2) return Status::error("learn: the corpus needs at least 2 scans, found " + std::to_string(N));
    if (opt.components < 1 || opt.components > PN_MODEL_MAX_BASES) return Status::error("learn: components must be 1..1024");
    if (opt.type_bins < 1 || opt.type_bins > 1024) return Status::error("learn: type_bins must be 1..1024");
    const uint64_t s_bytes = uint64_t(R) * N * sizeof(float);
    rep.scans = (uint32_t)N;
    rep.vertices = (uint32_t)V;
    rep.triangles = (uint32_t)F;
    rep.parts = (uint32_t)P;
    rep.s_matrix_bytes = s_bytes;
    const unsigned threads = std::max(1u, opt.threads);
    auto report = [&](float f, const char* stage) {
        if (!progress.report(f, stage)) throw Cancelled{};
    };

    try {
        report(0.f, "factoring eq. 5");
        ShapeFitter fitter;
        if (Status s = fitter.init(mesh, opt.beta); !s) return s;
        rep.factor_nonzeros = fitter.factor_nonzeros();
        PoissonSolver poisson;
        if (Status s = poisson.init(mesh); !s) return s;

        // ---- Pass over the scans: S into the shape matrix (float, one column per scan) ----
        ShapeMatrix shape_matrix;
        if (Status st = shape_matrix.init(s_bytes, opt.max_memory_bytes, opt.spill_directory); !st) return st;
        rep.s_matrix_spilled = shape_matrix.spilled();
        float* const Smat = shape_matrix.data();
        std::vector<float> pose(N * P * 3);
        std::vector<double> volume(N);
        std::vector<uint32_t> subject_of(N), trial_of(N);
        std::vector<std::string> subject_names;
        std::vector<Sex> subject_sex;
        std::map<std::string, uint32_t> subject_index;
        std::map<std::pair<uint32_t, std::string>, uint32_t> trial_index;
        std::vector<std::pair<uint32_t, std::string>> trial_keys;
        std::vector<std::vector<double>> subject_vsum;  // per subject: sum of vertex positions
        std::vector<uint32_t> subject_scans;

        const size_t batch = 8;
        const size_t round = batch * threads;
        std::vector<Scan> scans(round), next(round);
        auto read_round = [&](size_t first, std::vector<Scan>& buf) -> Status {
            for (size_t k = 0; k < round && first + k < N; ++k) {
                const size_t i = first + k;
                Scan& sc = buf[k];
                if (Status s = source.read(i, sc); !s) return s;
                if (sc.vertices.size() != V * 3)
                    return Status::error("scan " + std::to_string(i) + " (subject '" + sc.subject + "', trial '" + sc.trial + "'): " +
                                         std::to_string(sc.vertices.size() / 3) + " vertices, the template has " + std::to_string(V));
                for (float x : sc.vertices)
                    if (!std::isfinite(x)) return Status::error("scan " + std::to_string(i) + " (subject '" + sc.subject + "'): non-finite coordinate");
                if (sc.subject.empty()) return Status::error("scan " + std::to_string(i) + ": empty subject id");
                auto [it, fresh] = subject_index.emplace(sc.subject, (uint32_t)subject_names.size());
                if (fresh) {
                    subject_names.push_back(sc.subject);
                    subject_sex.push_back(sc.sex);
                    subject_vsum.emplace_back(V * 3, 0.0);
                    subject_scans.push_back(0);
                } else if (subject_sex[it->second] != sc.sex) {
                    return Status::error("scan " + std::to_string(i) + ": subject '" + sc.subject + "' changes sex between scans");
                }
                const uint32_t j = it->second;
                subject_of[i] = j;
                auto [tt, tfresh] = trial_index.emplace(std::make_pair(j, sc.trial), (uint32_t)trial_keys.size());
                if (tfresh) trial_keys.emplace_back(j, sc.trial);
                trial_of[i] = tt->second;
                subject_scans[j]++;
                std::vector<double>& acc = subject_vsum[j];
                for (size_t c = 0; c < V * 3; ++c) acc[c] += sc.vertices[c];
            }
            return {};
        };
        auto fit_round = [&](size_t first, std::vector<Scan>& buf) {
            std::vector<std::future<void>> jobs;
            for (unsigned w = 0; w < threads; ++w) {
                const size_t b0 = first + w * batch;
                if (b0 >= N) break;
                const size_t count = std::min(batch, N - b0);
                jobs.push_back(std::async(std::launch::async, [&, w, b0, count] {
                    std::vector<const float*> ptr(count);
                    std::vector<ScanFit> fits(count);
                    for (size_t k = 0; k < count; ++k) ptr[k] = buf[w * batch + k].vertices.data();
                    fitter.fit(ptr.data(), count, fits.data());
                    for (size_t k = 0; k < count; ++k) {
                        const size_t i = b0 + k;
                        std::copy(fits[k].shape.begin(), fits[k].shape.end(), Smat + i * R);
                        std::copy(fits[k].pose.begin(), fits[k].pose.end(), pose.begin() + i * P * 3);
                        volume[i] = fits[k].volume_l;
                    }
                }));
            }
            for (auto& j : jobs) j.get();
        };
        const auto t_scans = Clock::now();
        if (Status s = read_round(0, scans); !s) return s;
        for (size_t first = 0; first < N; first += round) {
            // Fit this round on worker threads while the next one is read here.
            auto fitting = std::async(std::launch::async, [&] { fit_round(first, scans); });
            Status st;
            if (first + round < N) st = read_round(first + round, next);
            fitting.get();
            if (!st) return st;
            std::swap(scans, next);
            report(0.02f + 0.68f * float(std::min(N, first + round)) / float(N), "scans");
        }
        rep.seconds_scans = seconds_since(t_scans);
        const size_t J = subject_names.size(), T = trial_keys.size();
        if (J < 1) return Status::error("learn: no subjects");
        rep.subjects = (uint32_t)J;
        for (size_t j = 0; j < J; ++j) rep.subjects_by_sex[(int)subject_sex[j]]++;
        for (size_t j = 0; j < J; ++j)
            if (subject_scans[j] < 2)
                rep.warnings.push_back("subject '" + subject_names[j] + "' has a single scan: it contributes no breathing variation");

        // ---- Per subject: mean mesh volume, D_j, a_j; B and c in place ----
        std::vector<double> mean_volume(J);
        {
            std::vector<float> mean(V * 3);
            for (size_t j = 0; j < J; ++j) {
                for (size_t c = 0; c < V * 3; ++c) mean[c] = float(subject_vsum[j][c] / subject_scans[j]);
                mean_volume[j] = mesh_volume_l(mesh, mean.data());
            }
            subject_vsum.clear();
            subject_vsum.shrink_to_fit();
        }
        std::vector<double> v(N);
        for (size_t i = 0; i < N; ++i) v[i] = volume[i] - mean_volume[subject_of[i]];
        std::vector<std::vector<double>> D(J, std::vector<double>(R, 0.0));
        std::vector<std::vector<double>> a(J, std::vector<double>(P * 3, 0.0));
        for (size_t i = 0; i < N; ++i) {
            std::vector<double>& d = D[subject_of[i]];
            const float* s = &Smat[i * R];
            for (size_t r = 0; r < R; ++r) d[r] += s[r];
            for (size_t k = 0; k < P * 3; ++k) a[subject_of[i]][k] += pose[i * P * 3 + k];
        }
        for (size_t j = 0; j < J; ++j) {
            for (double& x : D[j]) x /= subject_scans[j];
            for (double& x : a[j]) x /= subject_scans[j];
        }
        for (size_t i = 0; i < N; ++i) {
            const std::vector<double>& d = D[subject_of[i]];
            float* s = &Smat[i * R];
            for (size_t r = 0; r < R; ++r) s[r] = float(s[r] - d[r]);
        }
        Eigen::MatrixXd C((Eigen::Index)N, (Eigen::Index)(P * 3));
        for (size_t i = 0; i < N; ++i)
            for (size_t k = 0; k < P * 3; ++k) C(i, k) = pose[i * P * 3 + k] - a[subject_of[i]][k];
        report(0.72f, "breathing PCA");

        // ---- PCA of B by its Gram matrix (N x N) ----
        const auto t_pca = Clock::now();
        Eigen::Map<const Eigen::MatrixXf> B(Smat, (Eigen::Index)R, (Eigen::Index)N);
        Eigen::MatrixXd K = Eigen::MatrixXd::Zero((Eigen::Index)N, (Eigen::Index)N);
        {
            // Row chunks in order; within a chunk, fixed column blocks of the lower triangle
            // spread over threads. Every entry sees the same operations in the same order
            // whatever the thread count, so the result is bit-identical.
            const Eigen::Index chunk = 2048, blk = 128;
            const Eigen::Index nb = ((Eigen::Index)N + blk - 1) / blk;
            for (Eigen::Index r0 = 0; r0 < (Eigen::Index)R; r0 += chunk) {
                const Eigen::Index rows = std::min<Eigen::Index>(chunk, (Eigen::Index)R - r0);
                const auto Bc = B.middleRows(r0, rows);
                std::vector<std::future<void>> jobs;
                for (unsigned w = 0; w < threads; ++w)
                    jobs.push_back(std::async(std::launch::async, [&, w] {
                        for (Eigen::Index b = w; b < nb; b += threads) {
                            const Eigen::Index c0 = b * blk, cols = std::min<Eigen::Index>(blk, (Eigen::Index)N - c0);
                            const Eigen::MatrixXf part = Bc.middleCols(c0, (Eigen::Index)N - c0).transpose() * Bc.middleCols(c0, cols);
                            K.block(c0, c0, (Eigen::Index)N - c0, cols) += part.cast<double>();
                        }
                    }));
                for (auto& j : jobs) j.get();
                report(0.72f + 0.13f * float(r0 + rows) / float(R), "breathing PCA (Gram matrix)");
            }
            K.triangularView<Eigen::StrictlyUpper>() = K.transpose();
        }
        report(0.86f, "breathing PCA (eigenvectors)");
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(K);
        if (es.info() != Eigen::Success) return Status::error("learn: the breathing PCA did not converge");
        const double trace = K.trace();
        rep.total_variance = trace;
        const double lmax = es.eigenvalues()[(Eigen::Index)N - 1];
        uint32_t M = 0;
        while (M < opt.components && M < N && es.eigenvalues()[(Eigen::Index)(N - 1 - M)] > 1e-9 * std::max(lmax, 1e-300)) ++M;
        if (M == 0) return Status::error("learn: the scans show no breathing variation (every subject's scans are identical)");
        if (M < opt.components)
            rep.warnings.push_back("only " + std::to_string(M) + " breathing components have non-zero variance (asked for " + std::to_string(opt.components) + ")");
        {
            // Noise floor: the median of the non-zero eigenvalues (B has rank N - J at most:
            // each subject's residuals sum to zero). Scan noise spreads evenly over directions.
            std::vector<double> ev;
            for (Eigen::Index i = 0; i < (Eigen::Index)N; ++i)
                if (es.eigenvalues()[i] > 1e-9 * std::max(lmax, 1e-300)) ev.push_back(es.eigenvalues()[i]);
            std::sort(ev.begin(), ev.end());
            const double floor = ev.empty() ? 0 : ev[ev.size() / 2];
            for (uint32_t m = 0; m < M; ++m)
                if (es.eigenvalues()[(Eigen::Index)(N - 1 - m)] > 3 * floor) rep.signal_components++;
            if (rep.signal_components < M)
                rep.warnings.push_back("only " + std::to_string(rep.signal_components) + " of " + std::to_string(M) +
                                       " breathing components rise above the scan-noise floor (3x the median eigenvalue); the others "
                                       "mostly hold noise, and their weights rest on noise");
        }
        std::vector<double> lambda(M);
        Eigen::MatrixXd U((Eigen::Index)N, (Eigen::Index)M);
        for (uint32_t m = 0; m < M; ++m) {
            lambda[m] = es.eigenvalues()[(Eigen::Index)(N - 1 - m)];
            U.col(m) = es.eigenvectors().col((Eigen::Index)(N - 1 - m));
        }
        // Sign: inhaling (v > 0) increases every coefficient's correlation with volume.
        std::vector<double> coef(N * M);
        for (uint32_t m = 0; m < M; ++m) {
            std::vector<double> b(N);
            for (size_t i = 0; i < N; ++i) b[i] = std::sqrt(lambda[m]) * U(i, m);
            if (correlation(b, v) < 0) U.col(m) = -U.col(m);
            for (size_t i = 0; i < N; ++i) coef[i * M + m] = std::sqrt(lambda[m]) * U(i, m);
        }
        Eigen::MatrixXf W_U((Eigen::Index)N, (Eigen::Index)M);
        for (uint32_t m = 0; m < M; ++m) W_U.col(m) = (U.col(m) / std::sqrt(lambda[m])).cast<float>();
        Eigen::MatrixXf G = B * W_U;  // R x M, unit columns
        rep.eigenvalues = lambda;
        rep.seconds_pca = seconds_since(t_pca);
        report(0.9f, "breathing model");

        const auto t_model = Clock::now();
        // ---- Per trial: eq. 7, and the breathing type (section 6.2) ----
        std::vector<std::vector<uint32_t>> trial_scans(T);
        std::vector<double> trial_svv(T, 0.0);  // sum of (v - mean v)^2 per trial: its eq. 7 slope's precision
        for (size_t i = 0; i < N; ++i) trial_scans[trial_of[i]].push_back((uint32_t)i);
        for (size_t t = 0; t < T; ++t) {
            double mv = 0;
            for (uint32_t i : trial_scans[t]) mv += v[i] / double(trial_scans[t].size());
            for (uint32_t i : trial_scans[t]) trial_svv[t] += (v[i] - mv) * (v[i] - mv);
        }
        std::vector<double> grad(F * 9), x0(V * 3), x1(V * 3);
        TorsoRegions torso;
        torso.init(mesh);
        rep.trials.assign(T, TrialReport{});
        std::vector<bool> has_line(T, false);
        // Eq. 7 on the current components (coef): every trial's line in v per coefficient.
        auto fit_lines = [&] {
            for (size_t t = 0; t < T; ++t) {
                TrialReport& tr = rep.trials[t];
                const uint32_t j = trial_keys[t].first;
                tr.subject = subject_names[j];
                tr.trial = trial_keys[t].second;
                tr.sex = subject_sex[j];
                tr.scans = (uint32_t)trial_scans[t].size();
                std::vector<double> tv;
                for (uint32_t i : trial_scans[t]) tv.push_back(v[i]);
                tr.v_min = (float)*std::min_element(tv.begin(), tv.end());
                tr.v_max = (float)*std::max_element(tv.begin(), tv.end());
                tr.w.assign(2 * M, 0.f);
                if (tr.scans < opt.min_scans_per_trial) {
                    tr.note = "fewer than " + std::to_string(opt.min_scans_per_trial) + " scans";
                    continue;
                }
                std::vector<double> Y(tr.scans * M);
                for (size_t k = 0; k < tr.scans; ++k)
                    for (uint32_t m = 0; m < M; ++m) Y[k * M + m] = coef[trial_scans[t][k] * M + m];
                bool ok = true;
                for (uint32_t m = 0; m < M && ok; ++m) {
                    double c0 = 0, c1 = 0;
                    ok = (tr.v_max - tr.v_min) > 0.01f && fit_line(tv, &Y[m], M, c0, c1);
                    tr.w[m] = (float)c0;
                    tr.w[M + m] = (float)c1;
                }
                if (!ok) {
                    tr.note = "no volume spread (max - min <= 0.01 L)";
                    continue;
                }
                {
                    double ss = 0, sr = 0, mean = 0;
                    for (size_t k = 0; k < tr.scans; ++k) mean += Y[k * M];
                    mean /= tr.scans;
                    for (size_t k = 0; k < tr.scans; ++k) {
                        const double pred = tr.w[0] + tr.w[M] * tv[k];
                        ss += (Y[k * M] - mean) * (Y[k * M] - mean);
                        sr += (Y[k * M] - pred) * (Y[k * M] - pred);
                    }
                    tr.r2_first = ss > 0 ? (float)(1 - sr / ss) : 0.f;
                }
                has_line[t] = true;
            }
        };
        fit_lines();
        // The type of every trial with a line (section 6.2).
        for (size_t t = 0; t < T; ++t) {
            if (!has_line[t]) continue;
            TrialReport& tr = rep.trials[t];
            const uint32_t j = trial_keys[t].first;
            std::vector<double> tv;
            for (uint32_t i : trial_scans[t]) tv.push_back(v[i]);
            // Section 6.2: the trial's predicted shapes at its maximum inhale and at its maximum
            // exhale, each with the trial's own breathing pose (a line in v per pose coordinate,
            // like eq. 7), through the same Poisson solve; the type is the chest share of the
            // torso's volume change between the two. The pose matters: a front-weighted bulge
            // tilts the rigid fit of its part, and a pose-normalized reconstruction would carry
            // that tilt as a counter-rotation into the neighbouring region's volume.
            std::vector<double> pose_line(P * 6, 0.0);
            {
                std::vector<double> pc(tr.scans);
                for (size_t q = 0; q < P * 3; ++q) {
                    for (size_t k = 0; k < tr.scans; ++k) pc[k] = pose[size_t(trial_scans[t][k]) * P * 3 + q];
                    double c0 = 0, c1 = 0;
                    if (!fit_line(tv, pc.data(), 1, c0, c1)) c0 = pc[0], c1 = 0;
                    pose_line[q * 2] = c0;
                    pose_line[q * 2 + 1] = c1;
                }
            }
            auto predict = [&](double vq, std::vector<double>& out) {
                std::vector<double> Rm(P * 9);
                for (size_t l = 0; l < P; ++l) {
                    double r[3];
                    for (int c = 0; c < 3; ++c) r[c] = pose_line[(l * 3 + c) * 2] + vq * pose_line[(l * 3 + c) * 2 + 1];
                    axis_angle_to_matrix(r, &Rm[l * 9]);
                }
                for (size_t f = 0; f < F; ++f) {
                    double S[9];
                    for (int k = 0; k < 9; ++k) {
                        const size_t r = f * 9 + k;
                        double d = D[j][r];
                        for (uint32_t m = 0; m < M; ++m) d += (tr.w[m] + double(tr.w[M + m]) * vq) * G(r, m);
                        S[k] = d;
                    }
                    const double* Rl = &Rm[mesh.part[f] * 9];
                    for (int a = 0; a < 3; ++a)
                        for (int b = 0; b < 3; ++b) grad[f * 9 + a * 3 + b] = Rl[a * 3] * S[b] + Rl[a * 3 + 1] * S[3 + b] + Rl[a * 3 + 2] * S[6 + b];
                }
                poisson.solve(grad.data(), out.data());
            };
            predict(tr.v_min, x0);
            predict(tr.v_max, x1);
            // The project's one chest-share definition (template_mesh.hpp, chest_share).
            const TorsoVolumes t0 = torso.volumes_l(x0.data()), t1 = torso.volumes_l(x1.data());
            const double dc = t1.chest_l - t0.chest_l, ds = t1.stomach_l - t0.stomach_l;
            tr.chest_dv_l = (float)dc;
            tr.stomach_dv_l = (float)ds;
            if (!(dc + ds > 1e-3)) {
                tr.note = "the predicted maximum inhale does not grow the torso (chest + stomach change " + std::to_string(dc + ds) + " L)";
                continue;
            }
            tr.type_raw = (float)chest_share(t0, t1);
            tr.type = std::clamp(tr.type_raw, 0.f, 1.f);
            tr.bin = std::min<uint32_t>(opt.type_bins - 1, (uint32_t)std::floor(tr.type * opt.type_bins));
            tr.used = true;
        }
        if (opt.chest_stomach_plane && M >= 2) {
            // ---- Components 1-2: the chest and stomach directions (docs/learn.md) ----
            PlaneResult pr = chest_stomach_plane(v, trial_scans, rep.trials, subject_of, M, trace, coef, G);
            rep.plane = pr.report;
            // A rotation within the span: the lines are refitted on the rotated coefficients; the
            // predicted shapes, hence the types, are those already found.
            if (pr.rotated) fit_lines();
            else rep.warnings.push_back("components 1-2 are the plain principal components: " + pr.report.note);
        }
        uint32_t used_trials = 0;
        for (const TrialReport& tr : rep.trials) {
            if (tr.used) ++used_trials;
            else rep.warnings.push_back("trial '" + tr.trial + "' of subject '" + tr.subject + "' not used: " + tr.note);
        }
        if (!used_trials) return Status::error("learn: no trial has enough scans with a volume spread to fit eq. 7");
        model = LearnedModel{};
        model.mesh = mesh;
        model.beta = opt.beta;
        model.basis_count = M;
        model.bases.resize(size_t(M) * R);
        for (uint32_t m = 0; m < M; ++m)
            for (size_t r = 0; r < R; ++r) model.bases[m * R + r] = G(r, m);
        model.components.resize(M);
        double explained = 0;
        for (uint32_t m = 0; m < M; ++m) {
            std::vector<double> b(N);
            for (size_t i = 0; i < N; ++i) b[i] = coef[i * M + m];
            pn_model_component& k = model.components[m];
            double var = 0;  // sum of b^2: lambda_m for a principal component
            for (double x : b) var += x * x;
            rep.component_variance.push_back(var);
            k.sigma = (float)std::sqrt(var / N);
            k.variance_explained = (float)(var / trace);
            k.volume_correlation = (float)correlation(b, v);
            explained += var / trace;
        }
        model.variance_explained = (float)std::min(1.0, explained);

        report(0.94f, "type bins");

        // ---- Type bins, aggregate linear models, table knots (section 6.3) ----
        const uint32_t nb = opt.type_bins;
        std::vector<std::vector<double>> binW(nb, std::vector<double>(2 * M, 0.0));
        rep.bins.resize(nb);
        for (uint32_t k = 0; k < nb; ++k) {
            pn_model_type_bin& b = rep.bins[k];
            b = pn_model_type_bin{};
            b.s_lo = float(k) / nb;
            b.s_hi = float(k + 1) / nb;
        }
        // A bin's aggregate model: its trials' eq. 7 lines averaged with weights proportional to
        // each trial's volume spread sum (v - mean v)^2, the precision of its fitted slope (a
        // trial spanning 0.1 L has a slope 30 times noisier than one spanning 0.5 L; unweighted,
        // such trials fill the table with noise-sized slopes of the noise components, and the
        // baked deltas get rough). This is the pooled least-squares slope of the bin's scans
        // with one intercept per trial.
        std::vector<double> s_sum(nb, 0.0), w_sum(nb, 0.0);
        for (size_t t = 0; t < T; ++t) {
            const TrialReport& tr = rep.trials[t];
            if (!tr.used) continue;
            rep.bins[tr.bin].trial_count++;
            s_sum[tr.bin] += tr.type;
            const double wt = std::max(trial_svv[t], 1e-12);
            w_sum[tr.bin] += wt;
            for (uint32_t q = 0; q < 2 * M; ++q) binW[tr.bin][q] += wt * tr.w[q];
        }
        int first = -1, last = -1;
        for (uint32_t k = 0; k < nb; ++k) {
            pn_model_type_bin& b = rep.bins[k];
            if (b.trial_count) {
                for (double& x : binW[k]) x /= w_sum[k];
                b.s_mean = float(s_sum[k] / b.trial_count);
                b.state = b.trial_count < opt.min_trials_per_bin ? PN_BIN_SPARSE : PN_BIN_DATA;
                if (first < 0) first = (int)k;
                last = (int)k;
                if (b.state == PN_BIN_SPARSE)
                    rep.warnings.push_back("type bin " + std::to_string(k) + " [" + std::to_string(b.s_lo) + ", " + std::to_string(b.s_hi) + ") has only " +
                                           std::to_string(b.trial_count) + " trial(s): its knot rests on little data");
            } else {
                b.s_mean = 0.5f * (b.s_lo + b.s_hi);
            }
        }
        for (uint32_t k = 0; k < nb; ++k) {
            pn_model_type_bin& b = rep.bins[k];
            if (b.trial_count) continue;
            if ((int)k < first || (int)k > last) {
                b.state = PN_BIN_OUTSIDE;
                rep.warnings.push_back("type bin " + std::to_string(k) + " has no trials and lies outside the observed types: the model's type range excludes it (s is clamped there)");
            } else {
                b.state = PN_BIN_INTERPOLATED;
                int lo = (int)k - 1, hi = (int)k + 1;
                while (!rep.bins[lo].trial_count) --lo;
                while (!rep.bins[hi].trial_count) ++hi;
                const double u = double((int)k - lo) / double(hi - lo);
                for (uint32_t q = 0; q < 2 * M; ++q) binW[k][q] = (1 - u) * binW[lo][q] + u * binW[hi][q];
                rep.warnings.push_back("type bin " + std::to_string(k) + " has no trials: its knot is interpolated linearly between bins " +
                                       std::to_string(lo) + " and " + std::to_string(hi));
            }
        }
        model.bins = rep.bins;
        {
            // Too weak to trust: say so plainly (the bake reports the consequence on a character).
            uint32_t data_bins = 0;
            for (const pn_model_type_bin& b : rep.bins) data_bins += b.state == PN_BIN_DATA;
            auto weak = [&](const std::string& w) {
                rep.weaknesses.push_back(w);
                rep.warnings.push_back("WEAK MODEL: " + w);
            };
            if (J < 10) weak(std::to_string(J) + " subjects (10 or more recommended; the paper used 58)");
            if (used_trials < 2 * nb) weak(std::to_string(used_trials) + " usable trials for " + std::to_string(nb) + " type bins (2 per bin or more recommended)");
            if (data_bins * 2 < nb) weak("only " + std::to_string(data_bins) + " of " + std::to_string(nb) + " type bins rest on enough trials");
            if (rep.signal_components == 0) weak("no breathing component rises above the scan noise");
        }
        pn_weight_table_header& h = model.table_header;
        h = pn_weight_table_header{};
        h.kind = PN_TABLE_CUBIC_S_LINEAR_V;
        h.basis_count = M;
        h.v_knots = 0;
        const float width = 1.f / nb;
        if (first == last) {
            h.s_knots = 2;
            h.s_min = rep.bins[first].s_lo;
            h.s_max = rep.bins[first].s_hi;
            rep.warnings.push_back("every trial falls in one type bin: w_m does not depend on s");
            for (int q = 0; q < 2; ++q)
                for (uint32_t m = 0; m < M; ++m) {
                    model.table.push_back((float)binW[first][m]);
                    model.table.push_back((float)binW[first][M + m]);
                }
        } else {
            h.s_knots = uint32_t(last - first + 1);
            h.s_min = (first + 0.5f) * width;
            h.s_max = (last + 0.5f) * width;
            for (int k = first; k <= last; ++k)
                for (uint32_t m = 0; m < M; ++m) {
                    model.table.push_back((float)binW[k][m]);
                    model.table.push_back((float)binW[k][M + m]);
                }
        }
        {
            // The volume range of every scan, not only of the trials eq. 7 could use: the
            // breathing components were learned from all of them (short trials such as a held
            // maximum inhale or exhale carry the ends of the range, -1.5 .. +3 L, while the
            // fitted trials span a few tenths of a litre each); within it w_m is the bins' line
            // in v, which is what eq. 8 states. A table cut at the fitted trials' range would
            // clamp every larger breath.
            double lo = 1e300, hi = -1e300;
            for (const TrialReport& tr : rep.trials)
                if (tr.used) lo = std::min(lo, (double)tr.v_min), hi = std::max(hi, (double)tr.v_max);
            for (size_t i = 0; i < N; ++i) lo = std::min(lo, v[i]), hi = std::max(hi, v[i]);
            h.v_min = (float)lo;
            h.v_max = (float)hi;
            if (!(h.v_min < h.v_max)) h.v_max = h.v_min + 1e-3f;
        }
        model.table_header = h;

        // ---- Means per gender ----
        for (int g = 0; g < 2; ++g) {
            std::vector<double> ds(R, 0.0), ps(P * 3, 0.0);
            double vol = 0;
            uint32_t n = 0;
            for (size_t j = 0; j < J; ++j) {
                if ((int)subject_sex[j] != g) continue;
                for (size_t r = 0; r < R; ++r) ds[r] += D[j][r];
                for (size_t k = 0; k < P * 3; ++k) ps[k] += a[j][k];
                vol += mean_volume[j];
                ++n;
            }
            model.has_gender[g] = n > 0;
            if (!n) continue;
            model.mean_shape[g].resize(R);
            model.mean_pose[g].resize(P * 3);
            for (size_t r = 0; r < R; ++r) model.mean_shape[g][r] = float(ds[r] / n);
            for (size_t k = 0; k < P * 3; ++k) model.mean_pose[g][k] = float(ps[k] / n);
            model.rest_volume_l[g] = float(vol / n);
        }
        for (int g = 0; g < 2; ++g)
            if (!model.has_gender[g]) {
                model.mean_shape[g] = model.mean_shape[1 - g];
                model.mean_pose[g] = model.mean_pose[1 - g];
                rep.warnings.push_back(std::string("no ") + (g ? "female" : "male") + " subjects: the " + (g ? "female" : "male") +
                                       " mean shape, pose and pose model are copies of the other gender's");
            }

        // ---- Pose (sections 5.2, 6.4) ----
        report(0.96f, "pose model");
        const uint32_t Np = std::min<uint32_t>(opt.pose_components, (uint32_t)(P * 3));
        model.pose_component_count = Np;
        model.pose_vectors.assign(size_t(Np) * P * 3, 0.f);
        model.pose_components.assign(Np, pn_model_pose_component{});
        model.pose_regression.assign(4 * size_t(Np), 0.f);
        std::vector<double> pcoef(N * std::max<uint32_t>(Np, 1), 0.0);
        if (Np) {
            const Eigen::MatrixXd cov = (C.transpose() * C) / double(N);
            Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> pe(cov);
            const Eigen::Index D3 = (Eigen::Index)(P * 3);
            for (uint32_t n = 0; n < Np; ++n) {
                Eigen::VectorXd Pn = pe.eigenvectors().col(D3 - 1 - n);
                std::vector<double> p(N);
                for (size_t i = 0; i < N; ++i) p[i] = C.row(i).dot(Pn);
                double corr = correlation(p, v);
                if (corr < 0) {
                    Pn = -Pn;
                    for (double& x : p) x = -x;
                    corr = -corr;
                }
                for (size_t i = 0; i < N; ++i) pcoef[i * Np + n] = p[i];
                for (Eigen::Index k = 0; k < D3; ++k) model.pose_vectors[n * P * 3 + k] = (float)Pn[k];
                pn_model_pose_component& pc = model.pose_components[n];
                pc.variance = (float)std::max(0.0, pe.eigenvalues()[D3 - 1 - n]);
                pc.volume_correlation = (float)corr;
                pc.kept = std::fabs(corr) >= opt.pose_min_correlation ? 1u : 0u;
                rep.pose_eigenvalues.push_back(pc.variance);
                rep.pose_correlation.push_back(corr);
                rep.pose_kept.push_back(pc.kept != 0);
            }
            for (int g = 0; g < 2; ++g) {
                const int src = model.has_gender[g] ? g : 1 - g;
                std::vector<double> gv;
                std::vector<double> gp;
                for (size_t i = 0; i < N; ++i)
                    if ((int)subject_sex[subject_of[i]] == src) {
                        gv.push_back(v[i]);
                        for (uint32_t n = 0; n < Np; ++n) gp.push_back(pcoef[i * Np + n]);
                    }
                rep.pose_regression[g].assign(2 * Np, 0.0);
                for (uint32_t n = 0; n < Np; ++n) {
                    if (!model.pose_components[n].kept) continue;
                    double c0 = 0, c1 = 0;
                    if (gv.size() >= 2 && fit_line(gv, &gp[n], Np, c0, c1)) {
                        model.pose_regression[(g * 2 + 0) * Np + n] = (float)c0;
                        model.pose_regression[(g * 2 + 1) * Np + n] = (float)c1;
                        rep.pose_regression[g][n] = c0;
                        rep.pose_regression[g][Np + n] = c1;
                    }
                }
            }
            for (uint32_t n = 0; n < Np; ++n)
                if (!model.pose_components[n].kept)
                    rep.warnings.push_back("pose component " + std::to_string(n + 1) + " dropped: |correlation with volume| " +
                                           std::to_string(std::fabs(rep.pose_correlation[n])) + " < " + std::to_string(opt.pose_min_correlation));
        }
        model.pose_coef.assign(2 * P * 6, 0.f);
        for (int g = 0; g < 2; ++g) {
            double worst = 0;
            for (size_t l = 0; l < P; ++l) {
                double slope[3] = {0, 0, 0};
                for (int c = 0; c < 3; ++c) {
                    double c0 = 0, c1 = 0;
                    for (uint32_t n = 0; n < Np; ++n) {
                        const double pv = model.pose_vectors[n * P * 3 + l * 3 + c];
                        c0 += model.pose_regression[(g * 2 + 0) * Np + n] * pv;
                        c1 += model.pose_regression[(g * 2 + 1) * Np + n] * pv;
                    }
                    model.pose_coef[(g * P + l) * 6 + c] = (float)c0;
                    model.pose_coef[(g * P + l) * 6 + 3 + c] = (float)c1;
                    slope[c] = c1;
                }
                worst = std::max(worst, std::sqrt(slope[0] * slope[0] + slope[1] * slope[1] + slope[2] * slope[2]));
            }
            rep.pose_degrees_per_litre[g] = worst * 180.0 / M_PI;
        }

        // ---- Statistics by sex ----
        for (int g = 0; g < 2; ++g) {
            double st = 0, sr = 0;
            uint32_t n = 0;
            for (const TrialReport& tr : rep.trials)
                if (tr.used && (int)tr.sex == g) st += tr.type, sr += tr.v_max - tr.v_min, ++n;
            rep.mean_type_by_sex[g] = n ? st / n : 0;
            rep.mean_volume_range_by_sex[g] = n ? sr / n : 0;
        }
        if (opt.keep_scan_table) {
            rep.scan_rows.resize(N);
            for (size_t i = 0; i < N; ++i) {
                ScanRow& row = rep.scan_rows[i];
                row.trial = trial_of[i];
                row.v = (float)v[i];
                for (uint32_t m = 0; m < 4; ++m) row.b[m] = m < M ? (float)coef[i * M + m] : 0.f;
                for (uint32_t n = 0; n < 4; ++n) row.p[n] = n < Np ? (float)pcoef[i * Np + n] : 0.f;
            }
        }
        model.subject_count = (uint32_t)J;
        model.scan_count = (uint32_t)N;
        model.trial_count = used_trials;
        rep.seconds_model = seconds_since(t_model);
        rep.seconds_total = seconds_since(t_start);
        model.metadata_json = training_metadata_json(rep, opt);
        report(1.f, "done");
    } catch (const Cancelled&) {
        return Status::error("learn: cancelled");
    }
    if (report_out) *report_out = std::move(rep);
    return {};
}

Status check_scans(ScanSource& source, const Progress& progress, std::vector<BadScan>& bad) {
    bad.clear();
    const size_t N = source.scan_count(), V3 = source.mesh().vertices.size();
    Scan sc;
    for (size_t i = 0; i < N; ++i) {
        if ((i & 63) == 0 && !progress.report(float(i) / float(std::max<size_t>(N, 1)), "checking scans")) return Status::error("cancelled");
        const std::string name = source.scan_name(i);
        std::string reason;
        if (Status s = source.read(i, sc); !s) {
            reason = s.message();
            // The reader's messages start with the file name: the report has it in its own column.
            if (reason.compare(0, name.size() + 2, name + ": ") == 0) reason.erase(0, name.size() + 2);
        } else if (sc.vertices.size() != V3) {
            reason = std::to_string(sc.vertices.size() / 3) + " vertices, the template has " + std::to_string(V3 / 3);
        } else if (sc.subject.empty()) {
            reason = "empty subject id";
        } else {
            for (size_t c = 0; c < V3; ++c)
                if (!std::isfinite(sc.vertices[c])) {
                    reason = std::string(std::isnan(sc.vertices[c]) ? "NaN" : "infinite") + " coordinate (vertex " + std::to_string(c / 3) + ")";
                    break;
                }
        }
        if (!reason.empty()) {
            reason.shrink_to_fit();  // the list may be as long as the manifest
            bad.push_back({i, name, std::move(reason)});
        }
    }
    progress.report(1.f, "checking scans");
    return {};
}

ScanSubset::ScanSubset(ScanSource& base, const std::vector<BadScan>& bad) : base_(base) {
    std::vector<bool> drop(base.scan_count(), false);
    for (const BadScan& b : bad)
        if (b.index < drop.size()) drop[b.index] = true;
    for (size_t i = 0; i < drop.size(); ++i)
        if (!drop[i]) keep_.push_back(i);
}

Status ScanSubset::read(size_t index, Scan& out) {
    if (index >= keep_.size()) return Status::error("scan index out of range");
    return base_.read(keep_[index], out);
}

std::string ScanSubset::scan_name(size_t index) const {
    return index < keep_.size() ? base_.scan_name(keep_[index]) : "scan " + std::to_string(index);
}

}  // namespace pneuma::baker
