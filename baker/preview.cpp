// Preview: the character deformed by its baked asset exactly as the runtime does it (preview.hpp).
#include "pneuma/baker/preview.hpp"

#include <cctype>
#include <cmath>
#include <string>
#include <vector>

#include "pneuma/baker/gltf_export.hpp"
#include "pneuma/baker/io.hpp"

namespace pneuma::baker {

Status deform_character(const Character& c, const pn_baked& baked, const PreviewOptions& o, std::vector<float>& positions,
                        std::vector<float>* normals) {
    const uint32_t N = c.vertex_count();
    if (pn_baked_vertex_count(&baked) != N)
        return Status::error("preview: the asset has " + std::to_string(pn_baked_vertex_count(&baked)) + " vertices but the character " +
                             c.source + " has " + std::to_string(N) + " (was it baked for this character?)");
    if (!std::isfinite(o.s) || !std::isfinite(o.v)) return Status::error("preview: s and v must be finite");
    const uint32_t M = pn_baked_basis_count(&baked);
    std::vector<float> w(M + 1);
    if (pn_result r = pn_weights(&baked, o.s, o.v, w.data(), M + 1); r != PN_OK)
        return Status::error(std::string("preview: pn_weights: ") + pn_result_message(r));
    positions.assign(size_t(N) * 3, 0.f);
    pn_eval_job job{};
    job.baked = &baked;
    job.weights = w.data();
    job.k = M;
    job.rest = c.positions.data();
    job.rest_stride = 12;
    job.out = positions.data();
    job.out_stride = 12;
    job.out_count = N;
    if (pn_result r = pn_evaluate(&job); r != PN_OK) return Status::error(std::string("preview: pn_evaluate: ") + pn_result_message(r));
    if (normals) {
        if (o.normals && baked.normals) {
            normals->assign(size_t(N) * 3, 0.f);
            job.flags = PN_EVAL_NORMALS;
            job.rest = c.normals.data();
            job.out = normals->data();
            if (pn_result r = pn_evaluate(&job); r != PN_OK)
                return Status::error(std::string("preview: pn_evaluate (normals): ") + pn_result_message(r));
            for (uint32_t v = 0; v < N; ++v) {
                float* n = &(*normals)[size_t(v) * 3];
                const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                if (len > 0) n[0] /= len, n[1] /= len, n[2] /= len;
            }
        } else {
            *normals = c.normals;
        }
    }
    return {};
}

Status preview_to_file(const std::string& asset_path, const std::string& character_path, const std::string& out_path,
                       const PreviewOptions& o, const ImportOptions& import_options, std::vector<std::string>* notes) {
    AlignedBytes bytes;
    if (Status s = read_file(asset_path, bytes); !s) return s;
    pn_baked baked;
    if (pn_result r = pn_baked_load(bytes.data(), bytes.size(), &baked); r != PN_OK)
        return Status::error(asset_path + ": " + pn_result_message(r));
    Character c;
    if (Status s = import_character(character_path, import_options, c); !s) return s;
    std::vector<float> pos, nrm;
    if (Status s = deform_character(c, baked, o, pos, &nrm); !s) return Status::error(asset_path + " on " + character_path + ": " + s.message());
    std::string ext = out_path.size() >= 4 ? out_path.substr(out_path.size() - 4) : "";
    for (char& ch : ext) ch = (char)std::tolower((unsigned char)ch);
    if (ext == ".obj") return save_character_obj(out_path, c, &pos, &nrm);
    GltfScene scene;
    scene.character = &c;
    scene.positions = &pos;
    scene.normals = &nrm;
    return save_character_gltf(out_path, scene, {}, notes);
}

}  // namespace pneuma::baker
