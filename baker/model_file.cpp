// The learned model file (.pnml): writer, validating reader, and the model's own evaluation of
// w_m(s, v) and E(g, v). docs/format.md, section "Learned model", describes every byte.
#include "pneuma/baker/model_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "pneuma/baker/container_writer.hpp"
#include "pneuma/baker/model_compact.hpp"
#include "pneuma/pneuma.h"

namespace pneuma::baker {
namespace {

bool all_finite(const std::vector<float>& v) {
    for (float x : v)
        if (!std::isfinite(x)) return false;
    return true;
}

// Sizes implied by the counts; used by both writer and reader.
struct Layout {
    uint64_t V, F, P, M, N, A, B, S;
    uint64_t table_floats() const { return S * M * 2; }
};

Status check_model(const LearnedModel& m, const std::string& name) {
    const TemplateMesh& t = m.mesh;
    if (Status s = validate_template(t, name); !s) return s;
    if (t.anchor.empty()) return Status::error(name + ": anchor is empty (call resolve_anchor)");
    const size_t F = t.triangle_count(), P = t.part_names.size();
    const uint32_t M = m.basis_count, N = m.pose_component_count;
    if (M < 1 || M > PN_MODEL_MAX_BASES) return Status::error(name + ": basis_count must be 1..1024");
    if (m.bases.size() != size_t(M) * F * 9 || !all_finite(m.bases)) return Status::error(name + ": bases: M x F x 9 finite floats expected");
    if (m.components.size() != M) return Status::error(name + ": components: one per basis expected");
    if (m.storage_bits != 0) {
        if (m.storage_bits < 2 || m.storage_bits > PN_MODEL_PACKED_MAX_BITS) return Status::error(name + ": storage_bits must be 0 (float32) or 2..16");
        if (m.basis_steps.size() != M) return Status::error(name + ": basis_steps: one per basis expected");
        for (float st : m.basis_steps)
            if (!std::isfinite(st) || !(st > 0)) return Status::error(name + ": basis_steps must be positive and finite");
    }
    const pn_weight_table_header& h = m.table_header;
    if (h.kind != PN_TABLE_CUBIC_S_LINEAR_V || h.v_knots != 0 || h.basis_count != M || h.s_knots < 2 || h.s_knots > 1024 ||
        !std::isfinite(h.s_min) || !std::isfinite(h.s_max) || !(h.s_min < h.s_max) || !std::isfinite(h.v_min) ||
        !std::isfinite(h.v_max) || !(h.v_min < h.v_max))
        return Status::error(name + ": weight table header: kind 0, 2..1024 s knots, basis_count = M, finite ranges with min < max");
    if (m.table.size() != size_t(h.s_knots) * M * 2 || !all_finite(m.table)) return Status::error(name + ": weight table: s_knots x M x 2 finite floats expected");
    if (m.bins.empty() || m.bins.size() > 1024) return Status::error(name + ": 1..1024 type bins expected");
    for (int g = 0; g < 2; ++g) {
        if (m.mean_shape[g].size() != F * 9 || !all_finite(m.mean_shape[g])) return Status::error(name + ": mean_shape: F x 9 finite floats per gender expected");
        if (m.mean_pose[g].size() != P * 3 || !all_finite(m.mean_pose[g])) return Status::error(name + ": mean_pose: P x 3 finite floats per gender expected");
    }
    if (N > P * 3) return Status::error(name + ": more pose components than pose dimensions");
    if (m.pose_vectors.size() != size_t(N) * P * 3 || !all_finite(m.pose_vectors)) return Status::error(name + ": pose_vectors: N x P x 3 expected");
    if (m.pose_components.size() != N) return Status::error(name + ": pose_components: N expected");
    if (m.pose_regression.size() != size_t(2) * 2 * N || !all_finite(m.pose_regression)) return Status::error(name + ": pose_regression: 2 x 2 x N expected");
    if (m.pose_coef.size() != size_t(2) * P * 6 || !all_finite(m.pose_coef)) return Status::error(name + ": pose_coef: 2 x P x 2 x 3 expected");
    return {};
}

template <class T>
std::span<const uint8_t> bytes_of(const std::vector<T>& v) {
    return {(const uint8_t*)v.data(), v.size() * sizeof(T)};
}

pn_pose_joint make_joint(const std::string& n) {
    pn_pose_joint j{};
    std::memcpy(j.name, n.data(), std::min<size_t>(n.size(), PN_JOINT_NAME_SIZE - 1));
    j.name_hash = pn_hash_name(n.data(), n.size());
    return j;
}

// Catmull-Rom on uniform knots with linear ghost knots: the runtime's formula (runtime/weights.cpp),
// in double. Fills four knot indices and weights for parameter x in [lo, hi] over n knots.
void catmull_rom(double x, double lo, double hi, uint32_t n, uint32_t idx[4], double w[4]) {
    x = std::clamp(x, lo, hi);
    const double u = (x - lo) / (hi - lo) * double(n - 1);
    uint32_t i = (uint32_t)u;
    if (i > n - 2) i = n - 2;
    const double t = u - i, t2 = t * t, t3 = t2 * t;
    const double c[4] = {0.5 * (-t3 + 2 * t2 - t), 0.5 * (3 * t3 - 5 * t2 + 2), 0.5 * (-3 * t3 + 4 * t2 + t), 0.5 * (t3 - t2)};
    for (int j = 0; j < 4; ++j) w[j] = 0;
    const int base = (int)i - 1;
    for (int j = 0; j < 4; ++j) {
        const int q = base + j;
        if (q < 0) {
            w[1] += 2 * c[j];
            w[2] -= c[j];
        } else if (q > (int)n - 1) {
            w[2] += 2 * c[j];
            w[1] -= c[j];
        } else {
            w[j] += c[j];
        }
    }
    for (int j = 0; j < 4; ++j) idx[j] = (uint32_t)std::clamp(base + j, 0, (int)n - 1);
}

// Bounds-checked reader of one section.
struct Reader {
    const pn_container* c;
    const std::string* name;
    Status take(uint32_t kind, const char* label, uint64_t expected, const uint8_t*& out) const {
        uint64_t size = 0;
        out = (const uint8_t*)pn_container_section(c, kind, &size);
        if (!out) return Status::error(*name + ": missing section " + label);
        if (size != expected)
            return Status::error(*name + ": section " + label + " has " + std::to_string(size) + " bytes, " + std::to_string(expected) + " expected from the counts in MINF");
        return {};
    }
};

template <class T>
Status copy_floats(const uint8_t* p, uint64_t count, std::vector<T>& out, const std::string& what) {
    out.resize(count);
    if (count) std::memcpy(out.data(), p, count * sizeof(T));
    if constexpr (std::is_same_v<T, float>)
        for (float x : out)
            if (!std::isfinite(x)) return Status::error(what + ": value is NaN or infinite");
    return {};
}

}  // namespace

Status write_model(const LearnedModel& m, std::vector<uint8_t>& out) {
    if (Status s = check_model(m, "model"); !s) return s;
    const TemplateMesh& t = m.mesh;
    const uint32_t F = (uint32_t)t.triangle_count(), P = (uint32_t)t.part_names.size();
    pn_model_info info{};
    info.vertex_count = (uint32_t)t.vertex_count();
    info.triangle_count = F;
    info.part_count = P;
    info.basis_count = m.basis_count;
    info.pose_component_count = m.pose_component_count;
    info.anchor_count = (uint32_t)t.anchor.size();
    info.bin_count = (uint32_t)m.bins.size();
    info.subject_count = m.subject_count;
    info.scan_count = m.scan_count;
    info.trial_count = m.trial_count;
    info.flags = (m.has_gender[0] ? PN_MODEL_HAS_MALE : 0u) | (m.has_gender[1] ? PN_MODEL_HAS_FEMALE : 0u);
    info.beta = m.beta;
    info.variance_explained = m.variance_explained;
    info.rest_volume_l[0] = m.rest_volume_l[0];
    info.rest_volume_l[1] = m.rest_volume_l[1];

    ContainerWriter w;
    std::vector<uint8_t> b;
    append_pod(b, info);
    w.add(PN_SECTION_MODEL_INFO, b);
    w.add(PN_SECTION_TEMPLATE_VERTICES, bytes_of(t.vertices));
    w.add(PN_SECTION_TEMPLATE_TRIANGLES, bytes_of(t.triangles));
    b.assign(t.part.begin(), t.part.end());
    b.insert(b.end(), t.region.begin(), t.region.end());
    w.add(PN_SECTION_TEMPLATE_LABELS, b);
    b.clear();
    for (const std::string& n : t.part_names) append_pod(b, make_joint(n));
    w.add(PN_SECTION_PART_NAMES, b);
    w.add(PN_SECTION_ANCHOR, bytes_of(t.anchor));
    if (m.storage_bits)
        w.add(PN_SECTION_SHAPE_BASES_PACKED, pack_components(m));
    else
        w.add(PN_SECTION_SHAPE_BASES, bytes_of(m.bases));
    w.add(PN_SECTION_SHAPE_STATS, bytes_of(m.components));
    b.clear();
    append_pod(b, m.table_header);
    append_pod(b, m.table.data(), m.table.size());
    w.add(PN_SECTION_WEIGHTS, b);
    w.add(PN_SECTION_TYPE_BINS, bytes_of(m.bins));
    b.clear();
    for (int g = 0; g < 2; ++g) append_pod(b, m.mean_shape[g].data(), m.mean_shape[g].size());
    w.add(PN_SECTION_MEAN_SHAPE, b);
    b.clear();
    for (int g = 0; g < 2; ++g) append_pod(b, m.mean_pose[g].data(), m.mean_pose[g].size());
    w.add(PN_SECTION_MEAN_POSE, b);
    w.add(PN_SECTION_POSE_COMPONENTS, bytes_of(m.pose_components));
    w.add(PN_SECTION_POSE_VECTORS, bytes_of(m.pose_vectors));
    w.add(PN_SECTION_POSE_REGRESSION, bytes_of(m.pose_regression));
    // The runtime's POSE layout, so that the baker can copy it into a .pnb.
    b.clear();
    pn_pose_header ph{};
    ph.joint_count = P;
    append_pod(b, ph);
    for (const std::string& n : t.part_names) append_pod(b, make_joint(n));
    append_pod(b, m.pose_coef.data(), m.pose_coef.size());
    w.add(PN_SECTION_POSE, b);
    {
        nlohmann::json meta = nlohmann::json::parse(m.metadata_json, nullptr, false);
        if (meta.is_discarded() || !meta.is_object()) return Status::error("model: metadata is not a JSON object");
    }
    w.add(PN_SECTION_META, std::span<const uint8_t>((const uint8_t*)m.metadata_json.data(), m.metadata_json.size()));
    out = w.finish(PN_MAGIC_MODEL, m.storage_bits ? 2u : 1u);
    return {};
}

Status read_model(std::span<const uint8_t> bytes, const std::string& name, LearnedModel& m) {
    m = LearnedModel{};
    pn_container c;
    const pn_result r = pn_container_open(bytes.data(), bytes.size(), PN_MAGIC_MODEL, PN_MODEL_VERSION, &c);
    if (r != PN_OK) return Status::error(name + ": not a valid learned model (.pnml): " + pn_result_message(r));
    Reader rd{&c, &name};
    const uint8_t* p = nullptr;
    if (Status s = rd.take(PN_SECTION_MODEL_INFO, "MINF", sizeof(pn_model_info), p); !s) return s;
    pn_model_info info;
    std::memcpy(&info, p, sizeof(info));
    // Every count is bounded before any size is derived from it.
    if (info.vertex_count < 4 || info.vertex_count > PN_MODEL_MAX_VERTICES) return Status::error(name + ": MINF.vertex_count out of range (4..2^24)");
    if (info.triangle_count < 4 || info.triangle_count > PN_MODEL_MAX_TRIANGLES) return Status::error(name + ": MINF.triangle_count out of range (4..2^25)");
    if (info.part_count < 1 || info.part_count > PN_MODEL_MAX_PARTS) return Status::error(name + ": MINF.part_count out of range (1..255)");
    if (info.basis_count < 1 || info.basis_count > PN_MODEL_MAX_BASES) return Status::error(name + ": MINF.basis_count out of range (1..1024)");
    if (info.pose_component_count > info.part_count * 3) return Status::error(name + ": MINF.pose_component_count exceeds 3 x part_count");
    if (info.anchor_count < 1 || info.anchor_count > info.vertex_count) return Status::error(name + ": MINF.anchor_count out of range (1..vertex_count)");
    if (info.bin_count < 1 || info.bin_count > 1024) return Status::error(name + ": MINF.bin_count out of range (1..1024)");
    if (info.flags & ~(PN_MODEL_HAS_MALE | PN_MODEL_HAS_FEMALE)) return Status::error(name + ": MINF.flags has unknown bits");
    if (!std::isfinite(info.beta) || info.beta < 0 || !std::isfinite(info.variance_explained) || info.variance_explained < 0 ||
        info.variance_explained > 1.0001f || !std::isfinite(info.rest_volume_l[0]) || !std::isfinite(info.rest_volume_l[1]))
        return Status::error(name + ": MINF has a non-finite or out-of-range float");
    const uint64_t V = info.vertex_count, F = info.triangle_count, P = info.part_count, M = info.basis_count, N = info.pose_component_count;
    // Largest section is M x F x 9 floats: at most 1024 * 2^25 * 36 bytes, which fits in 64 bits,
    // and the container check has already bounded every section by the file size.
    TemplateMesh& t = m.mesh;
    if (Status s = rd.take(PN_SECTION_TEMPLATE_VERTICES, "TVRT", V * 12, p); !s) return s;
    if (Status s = copy_floats(p, V * 3, t.vertices, name + ": TVRT"); !s) return s;
    if (Status s = rd.take(PN_SECTION_TEMPLATE_TRIANGLES, "TTRI", F * 12, p); !s) return s;
    t.triangles.resize(F * 3);
    std::memcpy(t.triangles.data(), p, F * 12);
    if (Status s = rd.take(PN_SECTION_TEMPLATE_LABELS, "TLAB", F * 2, p); !s) return s;
    t.part.assign(p, p + F);
    t.region.assign(p + F, p + 2 * F);
    if (Status s = rd.take(PN_SECTION_PART_NAMES, "PART", P * sizeof(pn_pose_joint), p); !s) return s;
    for (uint64_t i = 0; i < P; ++i) {
        pn_pose_joint j;
        std::memcpy(&j, p + i * sizeof(j), sizeof(j));
        const size_t len = strnlen(j.name, PN_JOINT_NAME_SIZE);
        if (len == 0 || len >= PN_JOINT_NAME_SIZE) return Status::error(name + ": PART entry " + std::to_string(i) + ": name empty or not terminated");
        if (j.name_hash != pn_hash_name(j.name, len)) return Status::error(name + ": PART entry " + std::to_string(i) + ": name hash mismatch");
        t.part_names.emplace_back(j.name, len);
    }
    if (Status s = rd.take(PN_SECTION_ANCHOR, "ANCH", uint64_t(info.anchor_count) * 4, p); !s) return s;
    t.anchor.resize(info.anchor_count);
    std::memcpy(t.anchor.data(), p, t.anchor.size() * 4);
    if (Status s = validate_template(t, name + ": template"); !s) return s;

    if (c.header.version == 1) {
        if (Status s = rd.take(PN_SECTION_SHAPE_BASES, "GBAS", M * F * 36, p); !s) return s;
        if (Status s = copy_floats(p, M * F * 9, m.bases, name + ": GBAS"); !s) return s;
    } else {
        uint64_t size = 0;
        p = (const uint8_t*)pn_container_section(&c, PN_SECTION_SHAPE_BASES_PACKED, &size);
        if (!p) return Status::error(name + ": missing section GBPK (version 2 stores the components packed)");
        if (Status s = unpack_components({p, static_cast<size_t>(size)}, M, F, name, m); !s) return s;
    }
    if (Status s = rd.take(PN_SECTION_SHAPE_STATS, "GSTA", M * sizeof(pn_model_component), p); !s) return s;
    m.components.resize(M);
    std::memcpy(m.components.data(), p, M * sizeof(pn_model_component));
    for (const pn_model_component& k : m.components)
        if (!std::isfinite(k.sigma) || !std::isfinite(k.variance_explained) || !std::isfinite(k.volume_correlation))
            return Status::error(name + ": GSTA has a non-finite value");
    {
        uint64_t size = 0;
        p = (const uint8_t*)pn_container_section(&c, PN_SECTION_WEIGHTS, &size);
        if (!p) return Status::error(name + ": missing section WTAB");
        if (size < sizeof(pn_weight_table_header)) return Status::error(name + ": WTAB shorter than its header");
        std::memcpy(&m.table_header, p, sizeof(pn_weight_table_header));
        const pn_weight_table_header& h = m.table_header;
        if (h.kind != PN_TABLE_CUBIC_S_LINEAR_V || h.v_knots != 0) return Status::error(name + ": WTAB.kind must be 0 (cubic in s, linear in v) with v_knots 0");
        if (h.basis_count != M) return Status::error(name + ": WTAB.basis_count differs from MINF.basis_count");
        if (h.s_knots < 2 || h.s_knots > 1024) return Status::error(name + ": WTAB.s_knots out of range (2..1024)");
        if (!std::isfinite(h.s_min) || !std::isfinite(h.s_max) || !(h.s_min < h.s_max) || !std::isfinite(h.v_min) || !std::isfinite(h.v_max) || !(h.v_min < h.v_max))
            return Status::error(name + ": WTAB ranges must be finite with min < max");
        const uint64_t floats = uint64_t(h.s_knots) * M * 2;
        if (size != sizeof(pn_weight_table_header) + floats * 4) return Status::error(name + ": WTAB size disagrees with s_knots x basis_count");
        if (Status s = copy_floats(p + sizeof(pn_weight_table_header), floats, m.table, name + ": WTAB"); !s) return s;
    }
    if (Status s = rd.take(PN_SECTION_TYPE_BINS, "TBIN", uint64_t(info.bin_count) * sizeof(pn_model_type_bin), p); !s) return s;
    m.bins.resize(info.bin_count);
    std::memcpy(m.bins.data(), p, m.bins.size() * sizeof(pn_model_type_bin));
    for (const pn_model_type_bin& bin : m.bins)
        if (bin.state > PN_BIN_OUTSIDE || !std::isfinite(bin.s_lo) || !std::isfinite(bin.s_hi) || !std::isfinite(bin.s_mean))
            return Status::error(name + ": TBIN entry has a bad state or a non-finite bound");
    if (Status s = rd.take(PN_SECTION_MEAN_SHAPE, "MSHP", 2 * F * 36, p); !s) return s;
    for (int g = 0; g < 2; ++g)
        if (Status s = copy_floats(p + g * F * 36, F * 9, m.mean_shape[g], name + ": MSHP"); !s) return s;
    if (Status s = rd.take(PN_SECTION_MEAN_POSE, "MPOS", 2 * P * 12, p); !s) return s;
    for (int g = 0; g < 2; ++g)
        if (Status s = copy_floats(p + g * P * 12, P * 3, m.mean_pose[g], name + ": MPOS"); !s) return s;
    if (Status s = rd.take(PN_SECTION_POSE_COMPONENTS, "PCMP", N * sizeof(pn_model_pose_component), p); !s) return s;
    m.pose_components.resize(N);
    if (N) std::memcpy(m.pose_components.data(), p, N * sizeof(pn_model_pose_component));
    for (const pn_model_pose_component& k : m.pose_components)
        if (!std::isfinite(k.variance) || !std::isfinite(k.volume_correlation) || k.kept > 1)
            return Status::error(name + ": PCMP entry has a non-finite value or kept not 0/1");
    if (Status s = rd.take(PN_SECTION_POSE_VECTORS, "PVEC", N * P * 12, p); !s) return s;
    if (Status s = copy_floats(p, N * P * 3, m.pose_vectors, name + ": PVEC"); !s) return s;
    if (Status s = rd.take(PN_SECTION_POSE_REGRESSION, "PREG", 4 * N * 4, p); !s) return s;
    if (Status s = copy_floats(p, 4 * N, m.pose_regression, name + ": PREG"); !s) return s;
    if (Status s = rd.take(PN_SECTION_POSE, "POSE", sizeof(pn_pose_header) + P * sizeof(pn_pose_joint) + 2 * P * 24, p); !s) return s;
    {
        pn_pose_header ph;
        std::memcpy(&ph, p, sizeof(ph));
        if (ph.joint_count != P) return Status::error(name + ": POSE.joint_count differs from MINF.part_count");
        for (uint64_t i = 0; i < P; ++i) {
            pn_pose_joint j;
            std::memcpy(&j, p + sizeof(ph) + i * sizeof(j), sizeof(j));
            if (std::strncmp(j.name, t.part_names[i].c_str(), PN_JOINT_NAME_SIZE) != 0 || j.name_hash != pn_hash_name(t.part_names[i].data(), t.part_names[i].size()))
                return Status::error(name + ": POSE joint " + std::to_string(i) + " differs from PART");
        }
        if (Status s = copy_floats(p + sizeof(ph) + P * sizeof(pn_pose_joint), 2 * P * 6, m.pose_coef, name + ": POSE"); !s) return s;
    }
    {
        uint64_t size = 0;
        const char* meta = (const char*)pn_container_section(&c, PN_SECTION_META, &size);
        if (!meta) return Status::error(name + ": missing section META");
        nlohmann::json j = nlohmann::json::parse(meta, meta + size, nullptr, false);
        if (j.is_discarded() || !j.is_object()) return Status::error(name + ": META is not a JSON object");
        m.metadata_json.assign(meta, size);
    }
    m.beta = info.beta;
    m.subject_count = info.subject_count;
    m.scan_count = info.scan_count;
    m.trial_count = info.trial_count;
    m.variance_explained = info.variance_explained;
    m.rest_volume_l = {info.rest_volume_l[0], info.rest_volume_l[1]};
    m.has_gender = {(info.flags & PN_MODEL_HAS_MALE) != 0, (info.flags & PN_MODEL_HAS_FEMALE) != 0};
    m.basis_count = info.basis_count;
    m.pose_component_count = info.pose_component_count;
    return check_model(m, name);
}

void model_weights(const LearnedModel& m, double s, double v, double* out) {
    const pn_weight_table_header& h = m.table_header;
    uint32_t idx[4];
    double w[4];
    catmull_rom(s, h.s_min, h.s_max, h.s_knots, idx, w);
    const double vc = std::clamp(v, (double)h.v_min, (double)h.v_max);
    const uint32_t M = h.basis_count;
    for (uint32_t k = 0; k < M; ++k) {
        double acc = 0;
        for (int j = 0; j < 4; ++j) {
            const float* knot = &m.table[(size_t(idx[j]) * M + k) * 2];
            acc += w[j] * (knot[0] + vc * knot[1]);
        }
        out[k] = acc;
    }
}

void model_pose_change(const LearnedModel& m, double g, double v, double* out) {
    const size_t P = m.part_count();
    const double vc = std::clamp(v, (double)m.table_header.v_min, (double)m.table_header.v_max);
    const double gc = std::clamp(g, 0.0, 1.0);
    for (size_t l = 0; l < P; ++l)
        for (int c = 0; c < 3; ++c) {
            const float* male = &m.pose_coef[(0 * P + l) * 6];
            const float* female = &m.pose_coef[(1 * P + l) * 6];
            const double a = male[c] + vc * male[3 + c], b = female[c] + vc * female[3 + c];
            out[l * 3 + c] = a + gc * (b - a);
        }
}

std::string describe_model_json(const LearnedModel& m) {
    nlohmann::json j;
    j["vertex_count"] = m.mesh.vertex_count();
    j["triangle_count"] = m.mesh.triangle_count();
    j["parts"] = m.mesh.part_names;
    j["anchor_vertices"] = m.mesh.anchor.size();
    size_t chest = 0, stomach = 0;
    for (uint8_t r : m.mesh.region) {
        chest += r == PN_REGION_CHEST;
        stomach += r == PN_REGION_STOMACH;
    }
    j["torso_triangles"] = {{"chest", chest}, {"stomach", stomach}};
    j["beta"] = m.beta;
    j["training"] = {{"subjects", m.subject_count},
                     {"scans", m.scan_count},
                     {"trials", m.trial_count},
                     {"male", m.has_gender[0]},
                     {"female", m.has_gender[1]},
                     {"rest_volume_l", {m.rest_volume_l[0], m.rest_volume_l[1]}}};
    j["basis_count"] = m.basis_count;
    if (m.storage_bits)
        j["component_storage"] = {{"kind", "packed integers (.pnml version 2)"}, {"bits", m.storage_bits}, {"steps", m.basis_steps}};
    else
        j["component_storage"] = {{"kind", "float32 (.pnml version 1)"}};
    j["variance_explained"] = m.variance_explained;
    nlohmann::json comps = nlohmann::json::array();
    for (const pn_model_component& k : m.components)
        comps.push_back({{"sigma", k.sigma}, {"variance_explained", k.variance_explained}, {"volume_correlation", k.volume_correlation}});
    j["components"] = comps;
    const pn_weight_table_header& h = m.table_header;
    j["weight_table"] = {{"kind", "cubic_s_linear_v"}, {"s_knots", h.s_knots}, {"s_range", {h.s_min, h.s_max}}, {"v_range_l", {h.v_min, h.v_max}}};
    static const char* states[] = {"data", "sparse", "interpolated", "outside"};
    nlohmann::json bins = nlohmann::json::array();
    for (const pn_model_type_bin& b : m.bins)
        bins.push_back({{"s", {b.s_lo, b.s_hi}}, {"trials", b.trial_count}, {"state", states[b.state]}, {"s_mean", b.s_mean}});
    j["type_bins"] = bins;
    nlohmann::json pose = nlohmann::json::array();
    for (const pn_model_pose_component& k : m.pose_components)
        pose.push_back({{"variance", k.variance}, {"volume_correlation", k.volume_correlation}, {"kept", k.kept != 0}});
    j["pose_components"] = pose;
    nlohmann::json meta = nlohmann::json::parse(m.metadata_json, nullptr, false);
    j["training_statistics"] = meta.is_discarded() ? nlohmann::json(m.metadata_json) : meta;
    return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace pneuma::baker
