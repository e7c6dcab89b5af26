// Compression (docs/characters.md#compression): the calibrated deltas become the character's own
// principal bases. The deltas of all the model's components are sampled over the asset's whole
// control range with the weights the runtime will compute (pn_weights on the calibrated table),
// an SVD of the sampled delta fields gives an orthogonal basis ordered by energy, and the fewest
// of its bases are kept whose largest error, over every vertex and every sample, is within the
// tolerance (a maximum, not an RMS: a small region that moves is kept even when its energy is
// small). The weight table is re-expressed in that basis knot by knot: the table's interpolation
// is linear in its knot values, so projecting each knot projects w(s, v) everywhere and the table
// kind is kept (a linear-in-v table stays linear, pn_collapse stays exact). The normal bases
// follow the same linear map as the position bases, so the full evaluation's normals are those
// of the model's components.
//
// The SVD runs in the components' coordinates (M x samples), not over the vertices: with the
// components' Gram matrix U^T U = V L V^T, the sampled fields U W = (U V L^-1/2) (L^1/2 V^T W)
// with U V L^-1/2 orthonormal, so the SVD of Y = L^1/2 V^T W = P S Z^T gives the fields' left
// singular vectors U C, C = V L^-1/2 P, and their coordinates P^T L^1/2 V^T w.
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "context.hpp"

namespace pneuma::baker::bake {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// The (s, v) points the deltas are sampled on: 8 per s knot interval and, for a bicubic table, 8
// per v knot interval; 9 evenly over v for a linear-in-v table (each vertex's error
// |e_a(s) + v e_b(s)| is convex in v, so its largest value over v is at the range's ends, which
// are samples). Knots and the range's edges are samples.
std::vector<std::array<float, 2>> range_samples(const RawBaked& raw) {
    const uint32_t ns = (raw.s_knots - 1) * 8 + 1;
    const uint32_t nv = raw.table_kind == PN_TABLE_BICUBIC ? (raw.v_knots - 1) * 8 + 1 : 9;
    std::vector<std::array<float, 2>> p;
    p.reserve(size_t(ns) * nv);
    for (uint32_t i = 0; i < ns; ++i)
        for (uint32_t j = 0; j < nv; ++j)
            p.push_back({raw.s_min + (raw.s_max - raw.s_min) * (float)i / (float)(ns - 1),
                         raw.v_min + (raw.v_max - raw.v_min) * (float)j / (float)(nv - 1)});
    return p;
}

// The principal bases of the sampled fields U W, in the components' coordinates.
struct Principal {
    MatrixXd C;      // M x r: basis i = sum_m C(m, i) component_m (orthonormal over the moving vertices)
    MatrixXd A;      // r x M: coordinates of a weight vector w in the basis (A = C^+ on U's range)
    VectorXd sigma;  // r singular values (energy order)
};

Principal principal_bases(const MatrixXd& U, const MatrixXd& W) {
    const Eigen::SelfAdjointEigenSolver<MatrixXd> gram(U.transpose() * U);
    const VectorXd& lam = gram.eigenvalues();  // ascending
    const Eigen::Index M = lam.size();
    const double top = std::max(lam.maxCoeff(), 0.0);
    // Components that add nothing the others do not (relative to float32 deltas) are left out.
    Eigen::Index r = 0;
    while (r < M && lam[M - 1 - r] > 1e-12 * top) ++r;
    Principal p;
    if (r == 0) return p;
    const MatrixXd V = gram.eigenvectors().rightCols(r);
    const VectorXd root = lam.tail(r).cwiseSqrt();
    const MatrixXd Y = root.asDiagonal() * V.transpose() * W;
    const Eigen::BDCSVD<MatrixXd> svd(Y, Eigen::ComputeThinU);
    const MatrixXd& P = svd.matrixU();
    p.C = V * root.cwiseInverse().asDiagonal() * P;
    p.A = P.transpose() * root.asDiagonal() * V.transpose();
    p.sigma = svd.singularValues();
    return p;
}

// err[k] = the largest |U w_j - sum_{i<k} B_i (A w_j)_i| over the moving vertices and the
// samples w_j, k = 0 .. r (metres), with B = U C. Samples in chunks of a few MiB.
std::vector<double> first_k_errors(const MatrixXd& U, const Principal& p, const MatrixXd& W) {
    const Eigen::Index r = p.C.cols(), rows = U.rows(), S = W.cols();
    const MatrixXd B = U * p.C;
    const MatrixXd Wp = p.A * W;
    std::vector<double> err(size_t(r) + 1, 0.0);
    const Eigen::Index chunk = std::max<Eigen::Index>(8, (Eigen::Index(1) << 19) / std::max<Eigen::Index>(1, rows));
    for (Eigen::Index j0 = 0; j0 < S; j0 += chunk) {
        const Eigen::Index c = std::min(chunk, S - j0);
        MatrixXd R = U * W.middleCols(j0, c);
        for (Eigen::Index k = 0; k <= r; ++k) {
            const double worst = Eigen::Map<const MatrixXd>(R.data(), 3, R.size() / 3).colwise().squaredNorm().maxCoeff();
            err[k] = std::max(err[k], std::sqrt(worst));
            if (k < r) R.noalias() -= B.col(k) * Wp.block(k, j0, 1, c);
        }
    }
    return err;
}

// Weight table in the kept basis: every knot's weights w become diag(1 / scale) A w.
std::vector<float> project_table(const RawBaked& raw, const MatrixXd& A) {
    const size_t M = raw.bases.size(), K = (size_t)A.rows();
    const size_t per = raw.table_kind == PN_TABLE_CUBIC_S_LINEAR_V ? 2 : 1;  // (intercept, slope) or one value
    const size_t knots = raw.table.size() / (M * per);
    std::vector<float> out(knots * K * per);
    for (size_t q = 0; q < knots; ++q)
        for (size_t c = 0; c < per; ++c) {
            VectorXd w(M);
            for (size_t m = 0; m < M; ++m) w[m] = raw.table[(q * M + m) * per + c];
            const VectorXd x = A * w;
            for (size_t i = 0; i < K; ++i) out[(q * K + i) * per + c] = (float)x[i];
        }
    return out;
}

// Fields of the kept basis over every vertex: out_i = sum_m C(m, i) in_m.
std::vector<std::vector<float>> combine(const std::vector<std::vector<float>>& in, const MatrixXd& C) {
    std::vector<std::vector<float>> out(C.cols(), std::vector<float>(in.empty() ? 0 : in[0].size(), 0.f));
    for (Eigen::Index i = 0; i < C.cols(); ++i) {
        std::vector<double> acc(out[i].size(), 0.0);
        for (size_t m = 0; m < in.size(); ++m) {
            const double c = C(m, i);
            for (size_t x = 0; x < acc.size(); ++x) acc[x] += c * in[m][x];
        }
        for (size_t x = 0; x < acc.size(); ++x) out[i][x] = (float)acc[x];
    }
    return out;
}

void identity_map(Context& cx) {
    cx.out.basis_from_model.assign(cx.M, std::vector<double>(cx.M, 0.0));
    for (uint32_t m = 0; m < cx.M; ++m) cx.out.basis_from_model[m][m] = 1.0;
    cx.out.weights_from_model = cx.out.basis_from_model;
}

}  // namespace

Status compress_bases(Context& cx) {
    RawBaked& raw = cx.out.raw;
    BakeReport& rep = cx.out.report;
    rep.model_basis_count = cx.M;
    identity_map(cx);
    if (!cx.o.compress) return {};
    if (!(cx.o.compress_tolerance_m >= 0) || !std::isfinite(cx.o.compress_tolerance_m))
        return Status::error(cx.at + "bake options: the compression tolerance must be a finite number >= 0 (metres)");
    if (cx.cancelled(0.86f, "compress")) return cx.cancel();

    // The moving vertices (those no component moves stay exactly still in every combination).
    const uint32_t N = cx.N, M = cx.M;
    std::vector<uint32_t> moving;
    for (uint32_t v = 0; v < N; ++v) {
        bool moves = false;
        for (uint32_t m = 0; m < M && !moves; ++m)
            for (int k = 0; k < 3; ++k) moves |= raw.bases[m][size_t(v) * 3 + k] != 0.f;
        if (moves) moving.push_back(v);
    }
    const std::vector<std::array<float, 2>> points = range_samples(raw);
    std::vector<float> wf;
    if (Status s = runtime_weights(raw, points, wf); !s) return Status::error(cx.at + s.message());
    MatrixXd U(moving.size() * 3, M), W(M, points.size());
    for (uint32_t m = 0; m < M; ++m)
        for (size_t a = 0; a < moving.size(); ++a)
            for (int k = 0; k < 3; ++k) U(a * 3 + k, m) = raw.bases[m][size_t(moving[a]) * 3 + k];
    for (size_t j = 0; j < points.size(); ++j)
        for (uint32_t m = 0; m < M; ++m) W(m, j) = wf[j * M + m];

    Principal p = principal_bases(U, W);
    if (p.C.cols() == 0) {
        rep.notes.push_back("compression: the bases move no vertex; the model's components are written as they are");
        return {};
    }
    const std::vector<double> err = first_k_errors(U, p, W);
    const double tol = cx.o.compress_tolerance_m;
    Eigen::Index keep = p.C.cols();
    for (Eigen::Index k = 1; k <= p.C.cols(); ++k)
        if (err[k] <= tol) {
            keep = k;
            break;
        }
    if (cx.cancelled(0.88f, "compress")) return cx.cancel();

    // Weights scaled to at most 1 in magnitude over the samples, so each basis holds the largest
    // displacement it contributes (metres) and int16 quantization is relative to that.
    MatrixXd C = p.C.leftCols(keep), A = p.A.topRows(keep);
    const MatrixXd Wp = A * W;
    for (Eigen::Index i = 0; i < keep; ++i) {
        const double scale = Wp.row(i).cwiseAbs().maxCoeff();
        if (scale > 0) C.col(i) *= scale, A.row(i) /= scale;
    }
    raw.table = project_table(raw, A);
    raw.bases = combine(raw.bases, C);
    if (!raw.normal_bases.empty()) raw.normal_bases = combine(raw.normal_bases, C);

    cx.out.basis_from_model.assign(keep, std::vector<double>(M));
    cx.out.weights_from_model.assign(keep, std::vector<double>(M));
    for (Eigen::Index i = 0; i < keep; ++i)
        for (uint32_t m = 0; m < M; ++m) cx.out.basis_from_model[i][m] = C(m, i), cx.out.weights_from_model[i][m] = A(i, m);
    rep.compressed = true;
    rep.compression_samples = (uint32_t)points.size();
    rep.compression_tolerance_mm = tol * 1e3;
    rep.compression_error_mm = err[keep] * 1e3;
    rep.compression_error_by_k_mm.assign(err.size(), 0.f);
    for (size_t k = 0; k < err.size(); ++k) rep.compression_error_by_k_mm[k] = (float)(err[k] * 1e3);
    char b[300];
    std::snprintf(b, sizeof b,
                  "compressed: %u model components -> %u principal bases of the character, max error %.4f mm over %zu (s, v) "
                  "samples (tolerance %.3f mm)",
                  M, (uint32_t)keep, err[keep] * 1e3, points.size(), tol * 1e3);
    rep.notes.push_back(b);
    return {};
}

}  // namespace pneuma::baker::bake
