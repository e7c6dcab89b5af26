// .pnb v1 writer: validation of the raw form, sparsification, importance order, first-K
// error table, int16 quantization with a stated bound, and the section layout of docs/format.md.
#include "pneuma/baker/baked_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <nlohmann/json.hpp>

#include "pneuma/baker/container_writer.hpp"
#include "pneuma/pneuma.h"

namespace pneuma::baker {
namespace {

bool finite(const std::vector<float>& v) {
    return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
}

Status check(const RawBaked& raw) {
    const size_t M = raw.bases.size();
    if (raw.vertex_count == 0) return Status::error("baked asset: vertex_count is 0");
    if (raw.vertex_count > (1u << 24)) return Status::error("baked asset: vertex_count above 16M");
    if (M == 0 || M > 1024) return Status::error("baked asset: basis count must be 1..1024, got " + std::to_string(M));
    for (size_t m = 0; m < M; ++m) {
        if (raw.bases[m].size() != size_t(raw.vertex_count) * 3)
            return Status::error("baked asset: basis " + std::to_string(m) + " has " + std::to_string(raw.bases[m].size()) +
                                 " floats, expected vertex_count * 3 = " + std::to_string(size_t(raw.vertex_count) * 3));
        if (!finite(raw.bases[m])) return Status::error("baked asset: basis " + std::to_string(m) + " holds NaN or infinity");
    }
    if (!raw.normal_bases.empty()) {
        if (raw.normal_bases.size() != M) return Status::error("baked asset: normal bases must match the position bases in count");
        for (size_t m = 0; m < M; ++m)
            if (raw.normal_bases[m].size() != raw.bases[m].size() || !finite(raw.normal_bases[m]))
                return Status::error("baked asset: normal basis " + std::to_string(m) + " has the wrong size or NaN");
    }
    if (raw.s_knots < 2 || raw.s_knots > 1024) return Status::error("baked asset: weight table needs 2..1024 s knots");
    size_t expect;
    if (raw.table_kind == PN_TABLE_CUBIC_S_LINEAR_V) {
        if (raw.v_knots != 0) return Status::error("baked asset: a linear-in-v table has v_knots = 0");
        expect = size_t(raw.s_knots) * M * 2;
    } else if (raw.table_kind == PN_TABLE_BICUBIC) {
        if (raw.v_knots < 2 || raw.v_knots > 1024) return Status::error("baked asset: a bicubic table needs 2..1024 v knots");
        expect = size_t(raw.s_knots) * raw.v_knots * M;
    } else {
        return Status::error("baked asset: unknown weight table kind " + std::to_string(raw.table_kind));
    }
    if (raw.table.size() != expect)
        return Status::error("baked asset: weight table has " + std::to_string(raw.table.size()) + " floats, expected " +
                             std::to_string(expect));
    if (!finite(raw.table)) return Status::error("baked asset: weight table holds NaN or infinity");
    if (!(raw.s_min < raw.s_max) || !(raw.v_min < raw.v_max) || !std::isfinite(raw.s_max - raw.s_min) ||
        !std::isfinite(raw.v_max - raw.v_min))
        return Status::error("baked asset: control ranges need finite s_min < s_max and v_min < v_max");
    for (size_t j = 0; j < raw.joints.size(); ++j) {
        const RawPoseJoint& jt = raw.joints[j];
        if (jt.name.empty() || jt.name.size() >= PN_JOINT_NAME_SIZE)
            return Status::error("baked asset: joint " + std::to_string(j) + " name must be 1.." +
                                 std::to_string(PN_JOINT_NAME_SIZE - 1) + " bytes");
        if (jt.name.find('\0') != std::string::npos) return Status::error("baked asset: joint name holds a zero byte");
        for (size_t i = 0; i < j; ++i)
            if (raw.joints[i].name == jt.name) return Status::error("baked asset: joint name '" + jt.name + "' repeats");
        for (auto& g : jt.coef)
            for (auto& r : g)
                for (float x : r)
                    if (!std::isfinite(x)) return Status::error("baked asset: joint '" + jt.name + "' pose coefficient is not finite");
    }
    if (raw.joints.size() > 4096) return Status::error("baked asset: more than 4096 pose joints");
    if (!std::isfinite(raw.rest_volume_l) || raw.rest_volume_l < 0) return Status::error("baked asset: rest_volume_l must be >= 0");
    const nlohmann::json meta = nlohmann::json::parse(raw.metadata_json, nullptr, false);
    if (meta.is_discarded() || !meta.is_object()) return Status::error("baked asset: metadata is not a JSON object");
    return {};
}

// A table-only asset (one vertex, no bases) whose pn_weights are the runtime's for raw's table.
struct TableAsset {
    std::vector<float> aligned;
    pn_baked baked{};
    bool load(const RawBaked& raw) {
        const uint32_t M = (uint32_t)raw.bases.size();
        ContainerWriter cw;
        pn_baked_info info{};
        info.vertex_count = 1;
        info.basis_count = M;
        std::vector<uint8_t> b;
        append_pod(b, info);
        cw.add(PN_SECTION_INFO, b);
        std::vector<pn_basis_info> bi(M, pn_basis_info{1.f, 1.f, 0.f, 0.f});
        cw.add_pod(PN_SECTION_BASIS_INFO, bi);
        cw.add(PN_SECTION_BASES, {});
        std::vector<uint8_t> t;
        append_pod(t, pn_weight_table_header{raw.table_kind, raw.s_knots, raw.v_knots, M, raw.s_min, raw.s_max, raw.v_min, raw.v_max});
        append_pod(t, raw.table.data(), raw.table.size());
        cw.add(PN_SECTION_WEIGHTS, t);
        std::vector<uint8_t> bytes = cw.finish(PN_MAGIC_BAKED, PN_BAKED_VERSION);
        aligned.assign((bytes.size() + 3) / 4 + 4, 0.f);
        uint8_t* base = (uint8_t*)aligned.data();
        base += (16 - ((uintptr_t)base & 15)) & 15;
        std::memcpy(base, bytes.data(), bytes.size());
        return pn_baked_load(base, bytes.size(), &baked) == PN_OK;
    }
};

// Weight samples over the control range, as the runtime computes them.
std::vector<std::vector<float>> sample_weights(const RawBaked& raw) {
    const uint32_t M = (uint32_t)raw.bases.size();
    // s: 8 samples per knot interval; v: the ends suffice when linear (|a + v b| is convex in v),
    // 8 per knot interval otherwise.
    const uint32_t ns = (raw.s_knots - 1) * 8 + 1;
    const uint32_t nv = raw.table_kind == PN_TABLE_CUBIC_S_LINEAR_V ? 2 : (raw.v_knots - 1) * 8 + 1;
    std::vector<std::array<float, 2>> points;
    for (uint32_t i = 0; i < ns; ++i)
        for (uint32_t j = 0; j < nv; ++j)
            points.push_back({raw.s_min + (raw.s_max - raw.s_min) * (float)i / (float)(ns - 1),
                              raw.v_min + (raw.v_max - raw.v_min) * (float)j / (float)(nv - 1)});
    std::vector<float> w;
    if (!runtime_weights(raw, points, w)) return {};
    std::vector<std::vector<float>> out(points.size());
    for (size_t i = 0; i < points.size(); ++i) out[i].assign(w.begin() + i * M, w.begin() + (i + 1) * M);
    return out;
}

}  // namespace

Status runtime_weights(const RawBaked& raw, const std::vector<std::array<float, 2>>& points, std::vector<float>& out) {
    if (Status s = check(raw); !s) return s;
    TableAsset t;
    if (!t.load(raw)) return Status::error("baked asset: internal error loading the weight table");
    const uint32_t M = (uint32_t)raw.bases.size();
    out.assign(points.size() * M, 0.f);
    for (size_t i = 0; i < points.size(); ++i) pn_weights(&t.baked, points[i][0], points[i][1], out.data() + i * M, M);
    return {};
}

Status write_baked(const RawBaked& raw, const BakeWriteOptions& opt, std::vector<uint8_t>& out, BakeWriteStats* stats) {
    if (Status s = check(raw); !s) return s;
    if (opt.storage > PN_STORAGE_INT16) return Status::error("bake options: storage must be float32 or int16");
    if (!(opt.sparsity_tolerance_m >= 0)) return Status::error("bake options: sparsity tolerance must be >= 0");
    const uint32_t M = (uint32_t)raw.bases.size();
    const uint32_t N = raw.vertex_count;
    const std::vector<std::vector<float>> samples = sample_weights(raw);
    if (samples.empty()) return Status::error("baked asset: internal error sampling the weight table");

    // Importance: the largest displacement each basis alone causes over the control range.
    std::vector<double> basis_max(M, 0.0), importance(M, 0.0), wmax(M, 0.0);
    for (uint32_t m = 0; m < M; ++m) {
        for (uint32_t v = 0; v < N; ++v) {
            const float* d = &raw.bases[m][size_t(v) * 3];
            basis_max[m] = std::max(basis_max[m], std::sqrt(double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2]));
        }
        for (const auto& w : samples) wmax[m] = std::max(wmax[m], std::fabs(double(w[m])));
        importance[m] = wmax[m] * basis_max[m];
    }
    std::vector<uint32_t> order(M);
    std::iota(order.begin(), order.end(), 0u);
    if (opt.order_by_importance)
        std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return importance[a] > importance[b]; });

    // Displacement over the control range at full M decides which vertices are kept; the
    // suffix sums give the first-K error of every k.
    std::vector<double> vmax(N, 0.0), drop(M + 1, 0.0);
    std::vector<double> acc(size_t(N) * 3);
    for (const auto& w : samples) {
        std::fill(acc.begin(), acc.end(), 0.0);
        for (uint32_t i = M; i-- > 0;) {
            const uint32_t m = order[i];
            const double wm = w[m];
            double worst = 0;
            const float* basis = raw.bases[m].data();
            for (size_t x = 0; x < size_t(N) * 3; x += 3) {
                acc[x] += wm * basis[x];
                acc[x + 1] += wm * basis[x + 1];
                acc[x + 2] += wm * basis[x + 2];
                worst = std::max(worst, acc[x] * acc[x] + acc[x + 1] * acc[x + 1] + acc[x + 2] * acc[x + 2]);
            }
            drop[i] = std::max(drop[i], std::sqrt(worst));
        }
        for (uint32_t v = 0; v < N; ++v) {
            const double* a = &acc[size_t(v) * 3];
            vmax[v] = std::max(vmax[v], std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]));
        }
    }
    std::vector<uint32_t> kept;
    for (uint32_t v = 0; v < N; ++v)
        if (vmax[v] > opt.sparsity_tolerance_m) kept.push_back(v);
    std::vector<pn_vertex_run> runs;
    for (uint32_t v : kept) {
        if (!runs.empty() && runs.back().first + runs.back().count == v)
            ++runs.back().count;
        else
            runs.push_back(pn_vertex_run{v, 1});
    }
    const uint32_t A = (uint32_t)kept.size();
    const uint32_t P = (A + PN_LANE_PADDING - 1) / PN_LANE_PADDING * PN_LANE_PADDING;

    // Planes, quantized per basis: scale = max|coordinate| / 32767, error <= scale / 2.
    std::vector<pn_basis_info> binfo(M);
    float max_err = 0.f;
    auto planes = [&](const std::vector<std::vector<float>>& src, bool normals, std::vector<uint8_t>& bytes) {
        const size_t elem = opt.storage == PN_STORAGE_INT16 ? 2 : 4;
        bytes.assign(size_t(M) * 3 * P * elem, 0);
        for (uint32_t i = 0; i < M; ++i) {
            const std::vector<float>& basis = src[order[i]];
            float amax = 0.f;
            for (uint32_t v : kept)
                for (int c = 0; c < 3; ++c) amax = std::max(amax, std::fabs(basis[size_t(v) * 3 + c]));
            const float scale = opt.storage == PN_STORAGE_INT16 ? (amax > 0 ? amax / 32767.f : 1.f) : 1.f;
            (normals ? binfo[i].normal_scale : binfo[i].scale) = scale;
            if (!normals) {
                binfo[i].max_abs_m = amax;
                if (opt.storage == PN_STORAGE_INT16) max_err = std::max(max_err, scale * 0.5f);
            }
            for (int c = 0; c < 3; ++c)
                for (uint32_t a = 0; a < A; ++a) {
                    // blocked layout (format.h): ((slot / 32) * M * 3 + m * 3 + c) * 32 + slot % 32
                    const size_t at = ((size_t(a) / PN_BLOCK_SLOTS * M + i) * 3 + c) * PN_BLOCK_SLOTS + a % PN_BLOCK_SLOTS;
                    const float x = basis[size_t(kept[a]) * 3 + c];
                    if (elem == 2) {
                        const int16_t q = (int16_t)std::clamp(std::lround(x / scale), -32767l, 32767l);
                        std::memcpy(&bytes[at * 2], &q, 2);
                    } else {
                        std::memcpy(&bytes[at * 4], &x, 4);
                    }
                }
        }
    };
    std::vector<uint8_t> bases, normals;
    const bool have_normals = !raw.normal_bases.empty();
    planes(raw.bases, false, bases);
    if (have_normals) planes(raw.normal_bases, true, normals);
    for (uint32_t i = 0; i < M; ++i) binfo[i].drop_error_mm = (float)(drop[i] * 1000.0);
    if (!have_normals)
        for (auto& b : binfo) b.normal_scale = 0.f;

    pn_baked_info info{};
    info.vertex_count = N;
    info.affected_count = A;
    info.padded_count = P;
    info.run_count = (uint32_t)runs.size();
    info.basis_count = M;
    info.storage = opt.storage;
    info.has_normals = have_normals ? 1 : 0;
    info.joint_count = (uint32_t)raw.joints.size();
    info.max_error_m = max_err;
    info.rest_volume_l = raw.rest_volume_l;

    // Table columns follow the basis order.
    std::vector<float> table(raw.table.size());
    const size_t per_knot = raw.table_kind == PN_TABLE_CUBIC_S_LINEAR_V ? 2 : 1;
    const size_t knots = raw.table.size() / (size_t(M) * per_knot);
    for (size_t k = 0; k < knots; ++k)
        for (uint32_t i = 0; i < M; ++i)
            for (size_t c = 0; c < per_knot; ++c)
                table[(k * M + i) * per_knot + c] = raw.table[(k * M + order[i]) * per_knot + c];

    ContainerWriter cw;
    std::vector<uint8_t> b;
    append_pod(b, info);
    cw.add(PN_SECTION_INFO, b);
    cw.add_pod(PN_SECTION_RUNS, runs);
    cw.add_pod(PN_SECTION_BASIS_INFO, binfo);
    cw.add(PN_SECTION_BASES, bases);
    if (have_normals) cw.add(PN_SECTION_NORMALS, normals);
    b.clear();
    append_pod(b, pn_weight_table_header{raw.table_kind, raw.s_knots, raw.v_knots, M, raw.s_min, raw.s_max, raw.v_min, raw.v_max});
    append_pod(b, table.data(), table.size());
    cw.add(PN_SECTION_WEIGHTS, b);
    if (!raw.joints.empty()) {
        b.clear();
        pn_pose_header ph{};
        ph.joint_count = info.joint_count;
        append_pod(b, ph);
        for (const RawPoseJoint& jt : raw.joints) {
            pn_pose_joint pj{};
            std::memcpy(pj.name, jt.name.data(), jt.name.size());
            pj.name_hash = pn_hash_name(jt.name.data(), jt.name.size());
            append_pod(b, pj);
        }
        for (int g = 0; g < 2; ++g)
            for (const RawPoseJoint& jt : raw.joints)
                for (int t = 0; t < 2; ++t) append_pod(b, jt.coef[g][t].data(), 3);
        cw.add(PN_SECTION_POSE, b);
    }
    cw.add(PN_SECTION_META, std::span<const uint8_t>((const uint8_t*)raw.metadata_json.data(), raw.metadata_json.size()));
    out = cw.finish(PN_MAGIC_BAKED, PN_BAKED_VERSION);
    if (stats) {
        stats->affected_count = A;
        stats->run_count = info.run_count;
        stats->max_quantization_error_m = max_err;
        stats->basis_order = order;
        stats->drop_error_mm.assign(M, 0.f);
        for (uint32_t i = 0; i < M; ++i) stats->drop_error_mm[i] = binfo[i].drop_error_mm;
    }
    return {};
}

}  // namespace pneuma::baker
