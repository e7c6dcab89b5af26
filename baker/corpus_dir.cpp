// The corpus directory format (see corpus.hpp and docs/learn.md). Only this file knows the layout.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "pneuma/baker/corpus.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/mesh_io.hpp"

namespace pneuma::baker {
namespace {

namespace fs = std::filesystem;

class DirectorySource final : public ScanSource {
public:
    TemplateMesh mesh_;
    std::vector<CorpusEntry> entries_;
    fs::path root_;
    const TemplateMesh& mesh() const override { return mesh_; }
    size_t scan_count() const override { return entries_.size(); }
    Status read(size_t index, Scan& out) override {
        if (index >= entries_.size()) return Status::error("corpus: scan index out of range");
        const CorpusEntry& e = entries_[index];
        PlyMesh ply;
        if (Status s = read_ply((root_ / e.file).string(), ply); !s) return s;
        if (ply.vertices.size() != mesh_.vertices.size())
            return Status::error((root_ / e.file).string() + ": " + std::to_string(ply.vertices.size() / 3) + " vertices, the template has " +
                                 std::to_string(mesh_.vertex_count()) + " (scans must be registered to the template)");
        out.subject = e.subject;
        out.trial = e.trial;
        out.sex = e.sex;
        out.vertices = std::move(ply.vertices);
        return {};
    }
};

}  // namespace

Status open_corpus(const std::string& path, std::unique_ptr<ScanSource>& out) {
    fs::path manifest = path;
    if (fs::is_directory(manifest)) manifest /= "manifest.json";
    const std::string mname = manifest.string();
    AlignedBytes bytes;
    if (Status s = read_file(mname, bytes, uint64_t(1) << 30); !s) return s;
    nlohmann::json j = nlohmann::json::parse(bytes.data(), bytes.data() + bytes.size(), nullptr, false);
    if (j.is_discarded() || !j.is_object()) return Status::error(mname + ": not a JSON object");
    auto src = std::make_unique<DirectorySource>();
    src->root_ = manifest.parent_path();
    try {
        if (!j.contains("template") || !j["template"].is_string()) return Status::error(mname + ": field 'template' (PLY file name) missing");
        PlyMesh ply;
        if (Status s = read_ply((src->root_ / j["template"].get<std::string>()).string(), ply); !s) return s;
        TemplateMesh& m = src->mesh_;
        m.vertices = std::move(ply.vertices);
        m.triangles = std::move(ply.triangles);
        if (!j.contains("parts") || !j["parts"].is_object()) return Status::error(mname + ": field 'parts' {names, triangle_labels} missing");
        const auto& parts = j["parts"];
        if (!parts.contains("names") || !parts["names"].is_array()) return Status::error(mname + ": field 'parts.names' missing");
        for (const auto& n : parts["names"]) {
            if (!n.is_string()) return Status::error(mname + ": parts.names must be strings");
            m.part_names.push_back(n.get<std::string>());
        }
        if (!parts.contains("triangle_labels") || !parts["triangle_labels"].is_array()) return Status::error(mname + ": field 'parts.triangle_labels' missing");
        for (const auto& l : parts["triangle_labels"]) {
            if (!l.is_number_unsigned() || l.get<uint64_t>() > 254) return Status::error(mname + ": parts.triangle_labels must be integers 0..254");
            m.part.push_back((uint8_t)l.get<uint32_t>());
        }
        if (!j.contains("regions") || !j["regions"].is_array()) return Status::error(mname + ": field 'regions' (per triangle 0 none, 1 chest, 2 stomach) missing");
        for (const auto& r : j["regions"]) {
            if (!r.is_number_unsigned() || r.get<uint64_t>() > 2) return Status::error(mname + ": regions must be 0, 1 or 2");
            m.region.push_back((uint8_t)r.get<uint32_t>());
        }
        if (j.contains("anchor")) {
            if (!j["anchor"].is_array()) return Status::error(mname + ": 'anchor' must be an array of vertex indices");
            for (const auto& a : j["anchor"]) {
                if (!a.is_number_unsigned() || a.get<uint64_t>() > UINT32_MAX) return Status::error(mname + ": 'anchor' must hold vertex indices");
                m.anchor.push_back(a.get<uint32_t>());
            }
        }
        if (Status s = validate_template(m, mname + ": template"); !s) return s;
        if (!j.contains("scans") || !j["scans"].is_array()) return Status::error(mname + ": field 'scans' missing");
        size_t i = 0;
        for (const auto& s : j["scans"]) {
            const std::string at = mname + ": scans[" + std::to_string(i++) + "]";
            if (!s.is_object() || !s.contains("file") || !s["file"].is_string() || !s.contains("subject") || !s["subject"].is_string())
                return Status::error(at + ": needs string fields 'file' and 'subject'");
            CorpusEntry e;
            e.file = s["file"];
            e.subject = s["subject"];
            e.trial = s.contains("trial") && s["trial"].is_string() ? s["trial"].get<std::string>() : "default";
            const std::string sex = s.contains("sex") && s["sex"].is_string() ? s["sex"].get<std::string>() : "";
            if (sex == "male" || sex == "m") e.sex = Sex::male;
            else if (sex == "female" || sex == "f") e.sex = Sex::female;
            else return Status::error(at + ": field 'sex' must be \"male\" or \"female\"");
            src->entries_.push_back(std::move(e));
        }
    } catch (const nlohmann::json::exception& e) {
        return Status::error(mname + ": " + e.what());
    }
    out = std::move(src);
    return {};
}

Status write_corpus_manifest(const std::string& dir, const TemplateMesh& m, const std::vector<CorpusEntry>& scans) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return Status::error(dir + ": " + ec.message());
    if (Status s = write_ply(dir + "/template.ply", m.vertices, m.triangles); !s) return s;
    nlohmann::json j;
    j["template"] = "template.ply";
    j["parts"] = {{"names", m.part_names}, {"triangle_labels", m.part}};
    j["regions"] = m.region;
    if (!m.anchor.empty()) j["anchor"] = m.anchor;
    nlohmann::json list = nlohmann::json::array();
    for (const CorpusEntry& e : scans) list.push_back({{"file", e.file}, {"subject", e.subject}, {"sex", e.sex == Sex::male ? "male" : "female"}, {"trial", e.trial}});
    j["scans"] = list;
    return write_file_atomic(dir + "/manifest.json", j.dump(1, ' ', false, nlohmann::json::error_handler_t::replace));
}

}  // namespace pneuma::baker
