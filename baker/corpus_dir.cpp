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
    std::string scan_name(size_t index) const override {
        return index < entries_.size() ? (root_ / entries_[index].file).string() : "scan " + std::to_string(index);
    }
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

// The manifest is read with a SAX handler straight into the template labels and the scan list:
// no JSON tree is built, so memory is the labels (a byte each) and the entries (their strings),
// whatever the manifest's shape. Unknown keys are skipped; a known key given twice is refused.
namespace {

constexpr uint64_t kMaxManifestBytes = uint64_t(1) << 30;
constexpr size_t kMaxScans = 1000000;                  // corpus entries
constexpr size_t kMaxLabels = PN_MODEL_MAX_TRIANGLES;  // labels, regions, anchors

class ManifestReader final : public nlohmann::json_sax<nlohmann::json> {
public:
    using json = nlohmann::json;
    ManifestReader(const std::string& name, TemplateMesh& mesh, std::vector<CorpusEntry>& entries)
        : name_(name), mesh_(mesh), entries_(entries) {}

    std::string error;         // set when parsing stopped on a schema error
    std::string template_file;
    bool have_template = false, have_parts = false, have_names = false, have_labels = false, have_regions = false,
         have_scans = false;

    bool null() override { return scalar(Kind::other, 0, nullptr); }
    bool boolean(bool) override { return scalar(Kind::other, 0, nullptr); }
    bool number_integer(json::number_integer_t v) override { return v >= 0 ? scalar(Kind::uint, uint64_t(v), nullptr) : scalar(Kind::other, 0, nullptr); }
    bool number_unsigned(json::number_unsigned_t v) override { return scalar(Kind::uint, v, nullptr); }
    bool number_float(json::number_float_t, const json::string_t&) override { return scalar(Kind::other, 0, nullptr); }
    bool string(json::string_t& v) override { return scalar(Kind::string, 0, &v); }
    bool binary(json::binary_t&) override { return scalar(Kind::other, 0, nullptr); }

    bool start_object(std::size_t) override {
        const Ctx c = context();
        if (c == Ctx::skip) return push(Ctx::skip);
        if (c == Ctx::none) return push(Ctx::root);
        if (c == Ctx::root_value && key_ == "parts") {
            if (!claim(have_parts, "parts")) return false;
            return push(Ctx::parts);
        }
        if (c == Ctx::scans) {
            if (entries_.size() >= kMaxScans)
                return fail(": more than " + std::to_string(kMaxScans) + " scans (the limit of a corpus manifest)");
            entry_ = {};
            entry_file_ = entry_subject_ = false;
            sex_.clear();
            return push(Ctx::scan);
        }
        return element_error() && push(Ctx::skip);
    }
    bool key(json::string_t& k) override {
        key_ = k;
        return true;
    }
    bool end_object() override {
        const Ctx c = pop();
        if (c == Ctx::scan) {
            const std::string at = ": scans[" + std::to_string(entries_.size()) + "]";
            if (!entry_file_ || !entry_subject_) return fail(at + ": needs string fields 'file' and 'subject'");
            if (sex_ == "male" || sex_ == "m") entry_.sex = Sex::male;
            else if (sex_ == "female" || sex_ == "f") entry_.sex = Sex::female;
            else return fail(at + ": field 'sex' must be \"male\" or \"female\"");
            if (entry_.trial.empty()) entry_.trial = "default";
            entries_.push_back(std::move(entry_));
        }
        return true;
    }
    bool start_array(std::size_t) override {
        const Ctx c = context();
        if (c == Ctx::skip) return push(Ctx::skip);
        if (c == Ctx::none) return fail(": not a JSON object");
        if (c == Ctx::root_value) {
            if (key_ == "regions") return claim(have_regions, "regions") && push(Ctx::regions);
            if (key_ == "anchor") return claim(have_anchor_, "anchor") && push(Ctx::anchor);
            if (key_ == "scans") return claim(have_scans, "scans") && push(Ctx::scans);
        }
        if (c == Ctx::parts_value) {
            if (key_ == "names") return claim(have_names, "parts.names") && push(Ctx::names);
            if (key_ == "triangle_labels") return claim(have_labels, "parts.triangle_labels") && push(Ctx::labels);
        }
        return element_error() && push(Ctx::skip);
    }
    bool end_array() override {
        pop();
        return true;
    }
    bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& e) override {
        if (error.empty()) error = name_ + ": not valid JSON at byte " + std::to_string(position) + " (" + e.what() + ")";
        return false;
    }

private:
    // Where the next value goes. *_value: the value of a key inside root / parts / a scan.
    enum class Ctx : uint8_t { none, root, root_value, parts, parts_value, scan, scan_value, names, labels, regions, anchor, scans, skip };
    enum class Kind : uint8_t { uint, string, other };
    std::string name_;
    TemplateMesh& mesh_;
    std::vector<CorpusEntry>& entries_;
    std::vector<Ctx> stack_;
    std::string key_;
    CorpusEntry entry_;
    bool entry_file_ = false, entry_subject_ = false, have_anchor_ = false;
    std::string sex_;

    bool fail(const std::string& what) {
        if (error.empty()) error = name_ + what;
        return false;
    }
    // The context of the value now starting: inside an object, the value of key_.
    Ctx context() const {
        if (stack_.empty()) return Ctx::none;
        switch (stack_.back()) {
            case Ctx::root: return Ctx::root_value;
            case Ctx::parts: return Ctx::parts_value;
            case Ctx::scan: return Ctx::scan_value;
            default: return stack_.back();
        }
    }
    bool push(Ctx c) {
        stack_.push_back(c);
        return true;
    }
    Ctx pop() {
        const Ctx c = stack_.back();
        stack_.pop_back();
        return c;
    }
    bool claim(bool& have, const char* field) {
        if (have) return fail(": field '" + std::string(field) + "' given twice");
        have = true;
        return true;
    }
    // A value of the wrong type where a known field's value or element goes; anything under an
    // unknown key is skipped.
    bool element_error() {
        switch (context()) {
            case Ctx::none: return fail(": not a JSON object");
            case Ctx::root_value:
                if (key_ == "template") return fail(": field 'template' (PLY file name) missing");
                if (key_ == "parts") return fail(": field 'parts' {names, triangle_labels} missing");
                if (key_ == "regions") return fail(": field 'regions' (per triangle 0 none, 1 chest, 2 stomach) missing");
                if (key_ == "anchor") return fail(": 'anchor' must be an array of vertex indices");
                if (key_ == "scans") return fail(": field 'scans' missing");
                return true;
            case Ctx::parts_value:
                if (key_ == "names") return fail(": field 'parts.names' missing");
                if (key_ == "triangle_labels") return fail(": field 'parts.triangle_labels' missing");
                return true;
            case Ctx::scan_value:
                if (key_ == "file" || key_ == "subject") return fail(": scans[" + std::to_string(entries_.size()) + "]: needs string fields 'file' and 'subject'");
                if (key_ == "sex") sex_ = "?";
                return true;  // a non-string trial is "default", other keys are ignored
            case Ctx::names: return fail(": parts.names must be strings");
            case Ctx::labels: return fail(": parts.triangle_labels must be integers 0..254");
            case Ctx::regions: return fail(": regions must be 0, 1 or 2");
            case Ctx::anchor: return fail(": 'anchor' must hold vertex indices");
            case Ctx::scans: return fail(": scans[" + std::to_string(entries_.size()) + "]: needs string fields 'file' and 'subject'");
            default: return true;
        }
    }
    bool scalar(Kind kind, uint64_t u, std::string* str) {
        const Ctx c = context();
        auto too_many = [&](size_t n, const char* field) {
            return n >= kMaxLabels ? fail(": " + std::string(field) + ": more than 2^25 entries") : true;
        };
        switch (c) {
            case Ctx::skip: return true;
            case Ctx::root_value:
                if (key_ == "template" && kind == Kind::string) {
                    if (!claim(have_template, "template")) return false;
                    template_file = std::move(*str);
                    return true;
                }
                return element_error();
            case Ctx::scan_value:
                if (kind == Kind::string) {
                    if (key_ == "file") return entry_file_ = true, entry_.file = std::move(*str), true;
                    if (key_ == "subject") return entry_subject_ = true, entry_.subject = std::move(*str), true;
                    if (key_ == "trial") return entry_.trial = std::move(*str), true;
                    if (key_ == "sex") return sex_ = std::move(*str), true;
                    return true;
                }
                return element_error();
            case Ctx::names:
                if (kind != Kind::string) return element_error();
                if (mesh_.part_names.size() >= PN_MODEL_MAX_PARTS) return fail(": parts.names: more than 255 parts");
                mesh_.part_names.push_back(std::move(*str));
                return true;
            case Ctx::labels:
                if (kind != Kind::uint || u > 254) return element_error();
                if (!too_many(mesh_.part.size(), "parts.triangle_labels")) return false;
                mesh_.part.push_back(uint8_t(u));
                return true;
            case Ctx::regions:
                if (kind != Kind::uint || u > 2) return element_error();
                if (!too_many(mesh_.region.size(), "regions")) return false;
                mesh_.region.push_back(uint8_t(u));
                return true;
            case Ctx::anchor:
                if (kind != Kind::uint || u > UINT32_MAX) return element_error();
                if (!too_many(mesh_.anchor.size(), "anchor")) return false;
                mesh_.anchor.push_back(uint32_t(u));
                return true;
            default: return element_error();
        }
    }
};

}  // namespace

Status open_corpus(const std::string& path, std::unique_ptr<ScanSource>& out) {
    fs::path manifest = path;
    if (fs::is_directory(manifest)) manifest /= "manifest.json";
    const std::string mname = manifest.string();
    auto src = std::make_unique<DirectorySource>();
    src->root_ = manifest.parent_path();
    TemplateMesh& m = src->mesh_;
    {
        AlignedBytes bytes;
        if (Status s = read_file(mname, bytes, kMaxManifestBytes); !s) return s;
        ManifestReader reader(mname, m, src->entries_);
        const bool ok = nlohmann::json::sax_parse(bytes.data(), bytes.data() + bytes.size(), &reader);
        if (!ok) return Status::error(reader.error.empty() ? mname + ": not a JSON object" : reader.error);
        if (!reader.have_template) return Status::error(mname + ": field 'template' (PLY file name) missing");
        if (!reader.have_parts) return Status::error(mname + ": field 'parts' {names, triangle_labels} missing");
        if (!reader.have_names) return Status::error(mname + ": field 'parts.names' missing");
        if (!reader.have_labels) return Status::error(mname + ": field 'parts.triangle_labels' missing");
        if (!reader.have_regions) return Status::error(mname + ": field 'regions' (per triangle 0 none, 1 chest, 2 stomach) missing");
        if (!reader.have_scans) return Status::error(mname + ": field 'scans' missing");
        PlyMesh ply;
        if (Status s = read_ply((src->root_ / reader.template_file).string(), ply); !s) return s;
        m.vertices = std::move(ply.vertices);
        m.triangles = std::move(ply.triangles);
    }
    if (Status s = validate_template(m, mname + ": template"); !s) return s;
    src->entries_.shrink_to_fit();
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
