// pneuma-bake info: a JSON view of any Pneuma asset.
#include "pneuma/baker/info.hpp"

#include <cstring>
#include <nlohmann/json.hpp>

#include "pneuma/baker/clip.hpp"
#include "pneuma/baker/model_file.hpp"
#include "pneuma/pneuma.h"

namespace pneuma::baker {
namespace {

std::string fourcc(uint32_t k) {
    std::string s(4, ' ');
    for (int i = 0; i < 4; ++i) {
        const char c = (char)((k >> (8 * i)) & 0xFF);
        s[i] = (c >= 32 && c < 127) ? c : '?';
    }
    return s;
}

nlohmann::json container_json(const pn_container& c) {
    nlohmann::json j;
    j["magic"] = fourcc(c.header.magic);
    j["version"] = c.header.version;
    j["total_size"] = c.header.total_size;
    char crc[16];
    std::snprintf(crc, sizeof(crc), "0x%08x", c.header.checksum);
    j["checksum_crc32"] = crc;
    nlohmann::json secs = nlohmann::json::array();
    for (uint32_t i = 0; i < c.header.section_count; ++i) {
        const pn_section_entry& s = c.sections[i];
        secs.push_back({{"kind", fourcc(s.kind)}, {"version", s.version}, {"offset", s.offset}, {"size", s.size}});
    }
    j["sections"] = secs;
    return j;
}

nlohmann::json metadata_json(const char* meta, uint64_t size) {
    if (!meta) return nullptr;
    nlohmann::json m = nlohmann::json::parse(meta, meta + size, nullptr, false);
    if (m.is_discarded()) return std::string(meta, size);
    return m;
}

nlohmann::json baked_json(const pn_baked& b) {
    const pn_baked_info& i = *b.info;
    nlohmann::json j;
    j["vertex_count"] = i.vertex_count;
    j["affected_count"] = i.affected_count;
    j["padded_count"] = i.padded_count;
    j["run_count"] = i.run_count;
    j["basis_count"] = i.basis_count;
    j["storage"] = i.storage == PN_STORAGE_INT16 ? "int16" : "float32";
    j["has_normals"] = i.has_normals != 0;
    j["max_quantization_error_m"] = i.max_error_m;
    j["rest_volume_l"] = i.rest_volume_l;
    nlohmann::json bases = nlohmann::json::array();
    for (uint32_t m = 0; m < i.basis_count; ++m)
        bases.push_back({{"scale", b.basis_info[m].scale},
                         {"max_abs_m", b.basis_info[m].max_abs_m},
                         {"first_k_error_mm", b.basis_info[m].drop_error_mm}});
    j["bases"] = bases;
    const pn_weight_table_header& t = *b.table;
    j["weight_table"] = {{"kind", t.kind == PN_TABLE_CUBIC_S_LINEAR_V ? "cubic_s_linear_v" : "bicubic"},
                         {"s_knots", t.s_knots},
                         {"v_knots", t.v_knots},
                         {"s_range", {t.s_min, t.s_max}},
                         {"v_range_l", {t.v_min, t.v_max}}};
    nlohmann::json joints = nlohmann::json::array();
    for (uint32_t k = 0; k < i.joint_count; ++k) joints.push_back(pn_baked_joint_name(&b, k));
    j["pose_joints"] = joints;
    j["metadata"] = metadata_json(b.meta, b.meta_size);
    return j;
}

}  // namespace

Status describe_asset(std::span<const uint8_t> bytes, const std::string& name, std::string& json) {
    if (bytes.size() < 4) return Status::error(name + ": not a Pneuma asset (" + std::to_string(bytes.size()) + " bytes)");
    uint32_t magic;
    std::memcpy(&magic, bytes.data(), 4);
    nlohmann::json j;
    j["file"] = name;
    if (magic == PN_MAGIC_BAKED) {
        pn_baked b;
        const pn_result r = pn_baked_load(bytes.data(), bytes.size(), &b);
        if (r != PN_OK) return Status::error(name + ": invalid baked asset (.pnb): " + pn_result_message(r));
        j["kind"] = "baked";
        j["container"] = container_json(b.container);
        j["baked"] = baked_json(b);
    } else if (magic == PN_MAGIC_CLIP) {
        pn_clip c;
        const pn_result r = pn_clip_load(bytes.data(), bytes.size(), &c);
        if (r != PN_OK) return Status::error(name + ": invalid breath clip (.pnc): " + pn_result_message(r));
        j["kind"] = "clip";
        j["container"] = container_json(c.container);
        j["clip"] = nlohmann::json::parse(describe_clip_json(c));
        j["metadata"] = metadata_json(c.meta, c.meta_size);
    } else if (magic == PN_MAGIC_MODEL) {
        LearnedModel model;
        if (Status s = read_model(bytes, name, model); !s) return s;
        pn_container c;
        pn_container_open(bytes.data(), bytes.size(), magic, PN_MODEL_VERSION, &c);
        j["kind"] = "model";
        j["container"] = container_json(c);
        j["model"] = nlohmann::json::parse(describe_model_json(model));
    } else {
        return Status::error(name + ": not a Pneuma asset (magic '" + fourcc(magic) + "'; expected PNBK, PNML or PNCL)");
    }
    json = j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
    return {};
}

}  // namespace pneuma::baker
