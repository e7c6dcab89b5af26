// Loading and validating a baked asset (.pnb) in place, and its read-only queries.
#include "internal.h"

#include <math.h>
#include <string.h>

namespace {

// Limits that keep every size computation far from overflow; a real character is far below them.
constexpr uint32_t kMaxVertices = 1u << 24;
constexpr uint32_t kMaxBases = 1024;
constexpr uint32_t kMaxKnots = 1024;
constexpr uint32_t kMaxJoints = 4096;

bool finite_all(const float* p, uint64_t n) {
    for (uint64_t i = 0; i < n; ++i)
        if (!isfinite(p[i])) return false;
    return true;
}

pn_result validate(pn_baked& b) {
    uint64_t size = 0;
    const void* p = pn_container_section(&b.container, PN_SECTION_INFO, &size);
    if (!p) return PN_ERROR_MISSING_SECTION;
    if (size != sizeof(pn_baked_info)) return PN_ERROR_SIZE_MISMATCH;
    const pn_baked_info& info = *(const pn_baked_info*)p;
    b.info = &info;
    if (info.vertex_count > kMaxVertices || info.affected_count > info.vertex_count) return PN_ERROR_BAD_VALUE;
    if (info.padded_count != (info.affected_count + PN_LANE_PADDING - 1) / PN_LANE_PADDING * PN_LANE_PADDING)
        return PN_ERROR_SIZE_MISMATCH;
    if (info.basis_count == 0 || info.basis_count > kMaxBases) return PN_ERROR_BAD_VALUE;
    if (info.storage > PN_STORAGE_INT16 || info.has_normals > 1 || info.joint_count > kMaxJoints) return PN_ERROR_BAD_VALUE;
    if (!isfinite(info.max_error_m) || info.max_error_m < 0 || !isfinite(info.rest_volume_l) || info.rest_volume_l < 0)
        return PN_ERROR_BAD_VALUE;
    for (uint32_t r : info.reserved)
        if (r != 0) return PN_ERROR_BAD_VALUE;
    if (info.run_count > info.affected_count) return PN_ERROR_SIZE_MISMATCH;

    // Runs: sorted, disjoint, inside the mesh, covering exactly affected_count slots.
    p = pn_container_section(&b.container, PN_SECTION_RUNS, &size);
    if (!p && info.run_count) return PN_ERROR_MISSING_SECTION;
    if (size != (uint64_t)info.run_count * sizeof(pn_vertex_run)) return PN_ERROR_SIZE_MISMATCH;
    b.runs = (const pn_vertex_run*)p;
    uint64_t covered = 0, next_free = 0;
    for (uint32_t r = 0; r < info.run_count; ++r) {
        const pn_vertex_run& run = b.runs[r];
        if (run.count == 0 || run.first < next_free || (uint64_t)run.first + run.count > info.vertex_count)
            return PN_ERROR_INDEX_OUT_OF_RANGE;
        next_free = (uint64_t)run.first + run.count;
        covered += run.count;
    }
    if (covered != info.affected_count) return PN_ERROR_SIZE_MISMATCH;

    const uint64_t elem = info.storage == PN_STORAGE_INT16 ? 2 : 4;
    const uint64_t plane_values = (uint64_t)info.basis_count * 3 * info.padded_count;
    p = pn_container_section(&b.container, PN_SECTION_BASES, &size);
    if (!p) return PN_ERROR_MISSING_SECTION;
    if (size != plane_values * elem) return PN_ERROR_SIZE_MISMATCH;
    if (info.storage == PN_STORAGE_FLOAT32 && !finite_all((const float*)p, plane_values)) return PN_ERROR_BAD_VALUE;
    b.bases = p;
    p = pn_container_section(&b.container, PN_SECTION_NORMALS, &size);
    if (info.has_normals) {
        if (!p) return PN_ERROR_MISSING_SECTION;
        if (size != plane_values * elem) return PN_ERROR_SIZE_MISMATCH;
        if (info.storage == PN_STORAGE_FLOAT32 && !finite_all((const float*)p, plane_values)) return PN_ERROR_BAD_VALUE;
        b.normals = p;
    } else if (p) {
        return PN_ERROR_BAD_SECTION;
    }

    p = pn_container_section(&b.container, PN_SECTION_BASIS_INFO, &size);
    if (!p) return PN_ERROR_MISSING_SECTION;
    if (size != (uint64_t)info.basis_count * sizeof(pn_basis_info)) return PN_ERROR_SIZE_MISMATCH;
    b.basis_info = (const pn_basis_info*)p;
    for (uint32_t m = 0; m < info.basis_count; ++m) {
        const pn_basis_info& bi = b.basis_info[m];
        if (!finite_all(&bi.scale, 4) || bi.scale < 0 || bi.normal_scale < 0 || bi.drop_error_mm < 0 || bi.max_abs_m < 0)
            return PN_ERROR_BAD_VALUE;
    }

    p = pn_container_section(&b.container, PN_SECTION_WEIGHTS, &size);
    if (!p) return PN_ERROR_MISSING_SECTION;
    if (size < sizeof(pn_weight_table_header)) return PN_ERROR_SIZE_MISMATCH;
    const pn_weight_table_header& t = *(const pn_weight_table_header*)p;
    if (t.basis_count != info.basis_count) return PN_ERROR_SIZE_MISMATCH;
    if (t.s_knots < 2 || t.s_knots > kMaxKnots) return PN_ERROR_BAD_VALUE;
    uint64_t table_floats;
    if (t.kind == PN_TABLE_CUBIC_S_LINEAR_V) {
        if (t.v_knots != 0) return PN_ERROR_BAD_VALUE;
        table_floats = (uint64_t)t.s_knots * t.basis_count * 2;
    } else if (t.kind == PN_TABLE_BICUBIC) {
        if (t.v_knots < 2 || t.v_knots > kMaxKnots) return PN_ERROR_BAD_VALUE;
        table_floats = (uint64_t)t.s_knots * t.v_knots * t.basis_count;
    } else {
        return PN_ERROR_BAD_VALUE;
    }
    if (!finite_all(&t.s_min, 4) || !(t.s_min < t.s_max) || !(t.v_min < t.v_max)) return PN_ERROR_BAD_VALUE;
    if (size != sizeof(pn_weight_table_header) + table_floats * 4) return PN_ERROR_SIZE_MISMATCH;
    b.table = &t;
    b.table_data = (const float*)(&t + 1);
    if (!finite_all(b.table_data, table_floats)) return PN_ERROR_BAD_VALUE;

    p = pn_container_section(&b.container, PN_SECTION_POSE, &size);
    if (info.joint_count) {
        if (!p) return PN_ERROR_MISSING_SECTION;
        const uint64_t coef = (uint64_t)PN_GENDER_COUNT * info.joint_count * 6;
        if (size != sizeof(pn_pose_header) + info.joint_count * sizeof(pn_pose_joint) + coef * 4)
            return PN_ERROR_SIZE_MISMATCH;
        const pn_pose_header& ph = *(const pn_pose_header*)p;
        if (ph.joint_count != info.joint_count) return PN_ERROR_SIZE_MISMATCH;
        b.pose = &ph;
        b.joints = (const pn_pose_joint*)(&ph + 1);
        for (uint32_t j = 0; j < info.joint_count; ++j) {
            const pn_pose_joint& jt = b.joints[j];
            const size_t len = strnlen(jt.name, PN_JOINT_NAME_SIZE);
            if (len == 0 || len == PN_JOINT_NAME_SIZE || jt.name_hash != pn_hash_name(jt.name, len))
                return PN_ERROR_BAD_VALUE;
        }
        b.pose_coef = (const float*)(b.joints + info.joint_count);
        if (!finite_all(b.pose_coef, coef)) return PN_ERROR_BAD_VALUE;
    } else if (p) {
        return PN_ERROR_BAD_SECTION;
    }

    b.meta = (const char*)pn_container_section(&b.container, PN_SECTION_META, &b.meta_size);
    return PN_OK;
}

}  // namespace

extern "C" {

pn_result pn_baked_load(const void* data, size_t size, pn_baked* out) {
    if (!out) return PN_ERROR_NULL_ARGUMENT;
    memset(out, 0, sizeof(*out));
    pn_result r = pn_container_open(data, size, PN_MAGIC_BAKED, PN_BAKED_VERSION, &out->container);
    if (r == PN_OK) r = validate(*out);
    if (r != PN_OK) memset(out, 0, sizeof(*out));
    return r;
}

uint32_t pn_baked_vertex_count(const pn_baked* b) { return b && b->info ? b->info->vertex_count : 0; }
uint32_t pn_baked_affected_count(const pn_baked* b) { return b && b->info ? b->info->affected_count : 0; }
uint32_t pn_baked_basis_count(const pn_baked* b) { return b && b->info ? b->info->basis_count : 0; }
uint32_t pn_baked_joint_count(const pn_baked* b) { return b && b->info ? b->info->joint_count : 0; }

void pn_baked_ranges(const pn_baked* b, float* s_min, float* s_max, float* v_min, float* v_max) {
    const bool ok = b && b->table;
    if (s_min) *s_min = ok ? b->table->s_min : 0.f;
    if (s_max) *s_max = ok ? b->table->s_max : 0.f;
    if (v_min) *v_min = ok ? b->table->v_min : 0.f;
    if (v_max) *v_max = ok ? b->table->v_max : 0.f;
}

float pn_baked_lod_error_mm(const pn_baked* b, uint32_t k) {
    if (!b || !b->info || k >= b->info->basis_count) return 0.f;
    return b->basis_info[k].drop_error_mm;
}

uint32_t pn_baked_lod_for_error(const pn_baked* b, float max_error_mm) {
    if (!b || !b->info) return 0;
    for (uint32_t k = 0; k < b->info->basis_count; ++k)
        if (b->basis_info[k].drop_error_mm <= max_error_mm) return k;
    return b->info->basis_count;
}

uint32_t pn_baked_affected_indices(const pn_baked* b, uint32_t* out, uint32_t count) {
    if (!b || !b->info) return 0;
    uint32_t slot = 0;
    for (uint32_t r = 0; r < b->info->run_count && out; ++r)
        for (uint32_t i = 0; i < b->runs[r].count && slot < count; ++i) out[slot++] = b->runs[r].first + i;
    return b->info->affected_count;
}

const char* pn_baked_metadata(const pn_baked* b, uint64_t* size) {
    if (size) *size = b ? b->meta_size : 0;
    return b ? b->meta : nullptr;
}

const char* pn_baked_joint_name(const pn_baked* b, uint32_t j) {
    if (!b || !b->info || j >= b->info->joint_count) return nullptr;
    return b->joints[j].name;
}

int32_t pn_baked_find_joint(const pn_baked* b, const char* name) {
    if (!b || !b->info || !name) return -1;
    const size_t len = strnlen(name, PN_JOINT_NAME_SIZE);
    const uint32_t h = pn_hash_name(name, len);
    for (uint32_t j = 0; j < b->info->joint_count; ++j)
        if (b->joints[j].name_hash == h && strncmp(b->joints[j].name, name, PN_JOINT_NAME_SIZE) == 0) return (int32_t)j;
    return -1;
}

}  // extern "C"
