// The synthetic corpus writer (see synth_corpus.hpp) and PLY mesh I/O.
#include "pneuma/baker/synth_corpus.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "pneuma/baker/io.hpp"

namespace pneuma::baker {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

enum Trial { T_NORMAL, T_CHEST, T_STOMACH, T_FULL_INHALE, T_FULL_EXHALE };

// Lung volume at a random instant of a quiet breath (rest = 0 at end expiration): active
// inspiration for 41% of the cycle with a rounded flow peak, then passive expiration that
// decays roughly exponentially (PHYSIOLOGY.md, "Timing"; Ti/Ttot ~ 0.41).
double cycle_volume(double tidal, double phase) {
    const double ti = 0.41;
    if (phase < ti) return tidal * 0.5 * (1 - std::cos(M_PI * phase / ti));
    const double x = (phase - ti) / (1 - ti);
    return tidal * (std::exp(-4.0 * x) - x * std::exp(-4.0)) ;
}

struct ScanPlan {
    int trial = 0;
    int index = 0;
    BreathTarget target;
};

struct SubjectResult {
    std::string id;
    ShapeParams shape;
    BreathingTraits traits;
    double girth = 0, volume_l = 0;
    std::vector<ScanPlan> plans;
    double trial_s[5] = {0, 0, 0, 0, 0};
    std::vector<BreathScan> scans;  // positions released after writing
    std::vector<std::string> files;
    size_t bytes = 0;
    Status status;
};

std::string subject_id(int i, int n) {
    const int width = n >= 100 ? 3 : 2;
    std::string s = std::to_string(i + 1);
    return "s" + std::string(std::max(0, width - (int)s.size()), '0') + s;
}

uint64_t subject_seed(uint64_t seed, int i) {
    Rng r(seed * 0x9E3779B97F4A7C15ull + uint64_t(i) * 0xD1B54A32D192ED03ull + 0x5DEECE66Dull);
    return r.next();
}

// A trial has one breathing type (the paper assumes the subject keeps it through the trial,
// section 6.2): drawn once per trial, with a small breath-to-breath variation per scan.
constexpr double kScanShareSd = 0.02;

std::vector<ScanPlan> plan_scans(Rng& rng, const BreathingTraits& t, const SynthOptions& o, double trial_s[5]) {
    std::vector<ScanPlan> plans;
    auto add = [&](int trial, int index, double v) {
        ScanPlan p;
        p.trial = trial;
        p.index = index;
        p.target.v_l = v;
        p.target.s = std::clamp(trial_s[trial] + rng.normal(0, kScanShareSd), 0.02, 0.98);
        p.target.seed = rng.next() | 1;
        plans.push_back(p);
    };
    // Each draw is its own statement: function arguments are evaluated in an unspecified order
    // (g++ and clang differ), which would make the corpus depend on the compiler.
    trial_s[T_NORMAL] = std::clamp(t.normal_share + rng.normal(0, 0.03), 0.05, 0.95);
    // Deliberate chest breathing: the rib cage does nearly all of it.
    trial_s[T_CHEST] = std::clamp(rng.normal(0.88, 0.04), 0.05, 0.95);
    // Stomach breathing on instruction: how far a subject gets from their own quiet share
    // towards the belly alone varies between people (the paper, section 6.2: the instructed
    // trials give "only a crude classification of the type of breathing"). A subject gets a
    // share 1 - 0.8 u^2 (u uniform) of the way from the quiet share to 0.02: most nearly all of
    // it, some only a fifth, so these trials spread from s = 0.05 to about 0.65 and fill the
    // middle type bins too, while the trials near 0.1 that set the stomach direction stay the
    // majority. u comes from one normal draw (through its distribution function): as many draws
    // as before, so the rest of the corpus is unchanged.
    const double u = 0.5 * std::erfc(-rng.normal() / std::sqrt(2.0));
    const double belly_control = 1.0 - 0.8 * u * u;
    trial_s[T_STOMACH] = std::clamp(t.normal_share - belly_control * (t.normal_share - 0.02), 0.05, 0.95);
    // Extremes: bigger breaths are more rib-cage led (Verschakelen 1995).
    trial_s[T_FULL_INHALE] = std::clamp(t.normal_share + 0.08 + rng.normal(0, 0.03), 0.05, 0.95);
    trial_s[T_FULL_EXHALE] = std::clamp(t.normal_share + rng.normal(0, 0.03), 0.05, 0.95);
    for (int k = 0; k < o.scans_per_trial; ++k) {
        const double vt = t.tidal_l * std::clamp(rng.normal(1.0, 0.15), 0.6, 1.5);  // breath-to-breath variation
        const double v = cycle_volume(vt, rng.uniform());
        add(T_NORMAL, k, v);
    }
    for (int trial : {T_CHEST, T_STOMACH})
        for (int k = 0; k < o.scans_per_trial; ++k) {
            const double vt = t.tidal_l * rng.uniform(1.2, 2.2);  // deliberate, deeper breaths
            const double v = cycle_volume(vt, rng.uniform());
            add(trial, k, v);
        }
    for (int k = 0; k < o.extremes; ++k) {
        const double v = t.ic_l * rng.uniform(0.9, 1.0);
        add(T_FULL_INHALE, k, v);
    }
    for (int k = 0; k < o.extremes; ++k) {
        const double v = -t.erv_l * rng.uniform(0.85, 1.0);
        add(T_FULL_EXHALE, k, v);
    }
    return plans;
}

json shape_json(const ShapeParams& p) {
    return {{"sex", sex_name(p.sex)}, {"height_m", p.height_m}, {"bmi", p.bmi}, {"muscularity", p.muscularity},
            {"leg_length", p.leg_length}, {"arm_length", p.arm_length}, {"shoulder_width", p.shoulder_width},
            {"hip_width", p.hip_width}, {"bust", p.bust}};
}

json traits_json(const BreathingTraits& t) {
    return {{"age", t.age}, {"vital_capacity_l", t.vital_capacity_l}, {"erv_l", t.erv_l}, {"ic_l", t.ic_l},
            {"tidal_l", t.tidal_l}, {"normal_share", t.normal_share}, {"pump", t.pump}, {"belly_peak", t.belly_peak},
            {"belly_lateral", t.belly_lateral}, {"kyphosis_range_deg", t.kyphosis_range_deg},
            {"shoulder_rise_m", t.shoulder_rise_m}, {"rock_deg_per_l", t.rock_deg_per_l}, {"drift_deg", t.drift_deg},
            {"noise_mm", t.noise_mm}};
}

json pose_json(const BreathingPose& p) {
    json drift = json::object();
    for (int j = 0; j < JOINT_COUNT; ++j) drift[joint_name(j)] = {p.drift_deg[j][0], p.drift_deg[j][1], p.drift_deg[j][2]};
    return {{"spine_extension_deg", p.spine_extension_deg}, {"shoulder_rise_m", p.shoulder_rise_m},
            {"rock_deg", p.rock_deg}, {"drift_deg_xyz", drift}};
}

void put_u32(std::vector<uint8_t>& b, uint32_t v) {
    for (int i = 0; i < 4; ++i) b.push_back(uint8_t(v >> (8 * i)));
}
void put_f32(std::vector<uint8_t>& b, float f) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    put_u32(b, u);
}

}  // namespace

std::vector<uint8_t> encode_ply(const std::vector<Vec3>& positions, const std::vector<Triangle>* faces) {
    std::string header = "ply\nformat binary_little_endian 1.0\ncomment pneuma synthetic corpus\nelement vertex " +
                         std::to_string(positions.size()) + "\nproperty float x\nproperty float y\nproperty float z\n";
    if (faces) header += "element face " + std::to_string(faces->size()) + "\nproperty list uchar int vertex_indices\n";
    header += "end_header\n";
    std::vector<uint8_t> b(header.begin(), header.end());
    b.reserve(b.size() + positions.size() * 12 + (faces ? faces->size() * 13 : 0));
    for (const Vec3& p : positions) {
        put_f32(b, float(p.x));
        put_f32(b, float(p.y));
        put_f32(b, float(p.z));
    }
    if (faces)
        for (const Triangle& t : *faces) {
            b.push_back(3);
            for (uint32_t v : t) put_u32(b, v);
        }
    return b;
}

Status read_ply_mesh(const std::string& path, TriMesh& out) {
    AlignedBytes bytes;
    if (Status s = read_file(path, bytes); !s) return s;
    const char* data = (const char*)bytes.data();
    const size_t size = bytes.size();
    size_t pos = 0;
    int line_no = 0;
    auto next_line = [&](std::string& line) {
        if (pos >= size) return false;
        const char* nl = (const char*)std::memchr(data + pos, '\n', size - pos);
        const size_t end = nl ? size_t(nl - data) : size;
        line.assign(data + pos, end - pos);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        pos = nl ? end + 1 : size;
        ++line_no;
        return true;
    };
    auto err = [&](const std::string& what) { return Status::error(path + ":" + std::to_string(line_no) + ": " + what); };
    struct Prop {
        std::string name, type, count_type;
        bool list = false;
    };
    struct Element {
        std::string name;
        size_t count = 0;
        std::vector<Prop> props;
    };
    std::vector<Element> elements;
    std::string line;
    if (!next_line(line) || line != "ply") return err("not a PLY file (first line must be 'ply')");
    bool binary = false, header_done = false;
    while (next_line(line)) {
        std::istringstream in(line);
        std::string kw;
        in >> kw;
        if (kw == "format") {
            std::string f;
            in >> f;
            if (f == "binary_little_endian") binary = true;
            else if (f != "ascii") return err("PLY format '" + f + "' not supported (binary_little_endian or ascii)");
        } else if (kw == "element") {
            Element e;
            long long n = -1;
            in >> e.name >> n;
            if (n < 0 || n > (1ll << 31)) return err("bad element count");
            e.count = size_t(n);
            elements.push_back(e);
        } else if (kw == "property") {
            if (elements.empty()) return err("property before any element");
            Prop p;
            in >> p.type;
            if (p.type == "list") {
                p.list = true;
                in >> p.count_type >> p.type;
            }
            in >> p.name;
            elements.back().props.push_back(p);
        } else if (kw == "end_header") {
            header_done = true;
            break;
        }
    }
    if (!header_done) return err("no end_header");
    auto type_size = [](const std::string& t) -> int {
        if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
        if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
        if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
        if (t == "double" || t == "float64") return 8;
        return 0;
    };
    auto read_bin = [&](const std::string& t, double& v) -> bool {
        const int n = type_size(t);
        if (n == 0 || pos + n > size) return false;
        const uint8_t* p = (const uint8_t*)data + pos;
        pos += n;
        if (t == "float" || t == "float32") { float f; std::memcpy(&f, p, 4); v = f; }
        else if (t == "double" || t == "float64") { double d; std::memcpy(&d, p, 8); v = d; }
        else if (t == "uchar" || t == "uint8") v = p[0];
        else if (t == "char" || t == "int8") v = (int8_t)p[0];
        else if (t == "ushort" || t == "uint16") { uint16_t u; std::memcpy(&u, p, 2); v = u; }
        else if (t == "short" || t == "int16") { int16_t u; std::memcpy(&u, p, 2); v = u; }
        else if (t == "uint" || t == "uint32") { uint32_t u; std::memcpy(&u, p, 4); v = u; }
        else { int32_t u; std::memcpy(&u, p, 4); v = u; }
        return true;
    };
    std::string body_text;
    std::istringstream ascii;
    if (!binary) {
        ascii.str(std::string(data + pos, size - pos));
    }
    auto read_value = [&](const std::string& t, double& v) -> bool {
        if (binary) return read_bin(t, v);
        return bool(ascii >> v);
    };
    out.positions.clear();
    out.triangles.clear();
    for (const Element& e : elements) {
        int ix = -1, iy = -1, iz = -1, iface = -1;
        for (int i = 0; i < (int)e.props.size(); ++i) {
            const Prop& p = e.props[i];
            if (!p.list && type_size(p.type) == 0) return Status::error(path + ": element '" + e.name + "': unknown property type '" + p.type + "'");
            if (p.list && (type_size(p.count_type) == 0 || type_size(p.type) == 0))
                return Status::error(path + ": element '" + e.name + "': unknown list type");
            if (e.name == "vertex" && p.name == "x") ix = i;
            if (e.name == "vertex" && p.name == "y") iy = i;
            if (e.name == "vertex" && p.name == "z") iz = i;
            if (e.name == "face" && p.list && (p.name == "vertex_indices" || p.name == "vertex_index")) iface = i;
        }
        if (e.name == "vertex" && (ix < 0 || iy < 0 || iz < 0)) return Status::error(path + ": vertex element needs x, y and z");
        // Refuse counts the file cannot hold before allocating for them (hostile headers).
        size_t min_row = 0;
        for (const Prop& p : e.props) min_row += binary ? size_t(type_size(p.list ? p.count_type : p.type)) : 2;
        const size_t remaining = binary ? size - pos : size - pos + 1;
        if (min_row > 0 && e.count > remaining / min_row)
            return Status::error(path + ": element '" + e.name + "' claims " + std::to_string(e.count) + " rows; the file is truncated");
        if (e.name == "vertex") out.positions.resize(e.count);
        for (size_t r = 0; r < e.count; ++r) {
            for (int i = 0; i < (int)e.props.size(); ++i) {
                const Prop& p = e.props[i];
                if (p.list) {
                    double cnt;
                    if (!read_value(p.count_type, cnt) || cnt < 0 || cnt > 64)
                        return Status::error(path + ": element '" + e.name + "' row " + std::to_string(r) + ": truncated or bad list");
                    std::vector<uint32_t> idx((size_t)cnt);
                    for (auto& x : idx) {
                        double v;
                        if (!read_value(p.type, v)) return Status::error(path + ": element '" + e.name + "' row " + std::to_string(r) + ": truncated");
                        x = (uint32_t)v;
                    }
                    if (i == iface)
                        for (size_t k = 2; k < idx.size(); ++k) out.triangles.push_back({idx[0], idx[k - 1], idx[k]});
                } else {
                    double v;
                    if (!read_value(p.type, v)) return Status::error(path + ": element '" + e.name + "' row " + std::to_string(r) + ": truncated");
                    if (i == ix) out.positions[r].x = v;
                    if (i == iy) out.positions[r].y = v;
                    if (i == iz) out.positions[r].z = v;
                }
            }
        }
    }
    for (const Triangle& t : out.triangles)
        for (uint32_t v : t)
            if (v >= out.positions.size()) return Status::error(path + ": face index " + std::to_string(v) + " out of range");
    return {};
}

Status write_synthetic_corpus(const RiggedBody& tmpl, const SynthOptions& o, const std::string& dir_in,
                              SynthSummary* summary) {
    const auto t0 = std::chrono::steady_clock::now();
    if (o.subjects < 1 || o.subjects > 9999) return Status::error("synth: --subjects must be 1..9999");
    if (o.scans_per_trial < 0 || o.scans_per_trial > 10000) return Status::error("synth: --scans-per-trial must be 0..10000");
    if (o.extremes < 0 || o.extremes > 100) return Status::error("synth: --extremes must be 0..100");
    if (o.scans_per_trial == 0 && o.extremes == 0) return Status::error("synth: no scans requested");
    std::string dir = dir_in;
    while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
    std::error_code ec;
    if (fs::exists(dir, ec) && !(fs::is_directory(dir, ec) && fs::is_empty(dir, ec)))
        return Status::error(dir + ": exists and is not an empty directory (choose a new --out)");
    const std::string tmp = dir + ".partial";
    fs::remove_all(tmp, ec);
    if (!fs::create_directories(fs::path(tmp) / "scans", ec)) return Status::error(tmp + ": cannot create directory: " + ec.message());
    auto fail = [&](Status s) {
        std::error_code e2;
        fs::remove_all(tmp, e2);
        return s;
    };
    size_t total_bytes = 0;
    // Template and manifest skeleton.
    {
        const auto ply = encode_ply(tmpl.mesh.positions, &tmpl.mesh.triangles);
        total_bytes += ply.size();
        if (Status s = write_file_atomic(tmp + "/template.ply", ply); !s) return fail(s);
    }
    std::vector<SubjectResult> subjects(o.subjects);
    const size_t scans_per_subject = size_t(3 * o.scans_per_trial + 2 * o.extremes);
    const size_t total_scans = scans_per_subject * size_t(o.subjects);
    std::atomic<size_t> done{0};
    std::atomic<int> next{0};
    std::atomic<bool> stop{false};
    std::mutex progress_mutex;
    auto report = [&](const char* stage) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        if (!o.progress.report(float(double(done.load()) / double(total_scans)), stage)) stop = true;
    };
    report("synth");
    auto worker = [&]() {
        for (;;) {
            const int i = next++;
            if (i >= o.subjects || stop) return;
            SubjectResult& r = subjects[i];
            r.id = subject_id(i, o.subjects);
            Rng rng(subject_seed(o.seed, i));
            // Alternate sexes so every corpus is balanced.
            r.shape = sample_shape(rng, i % 2 == 0 ? BodySex::male : BodySex::female);
            const ShapedBody body = make_body(tmpl, r.shape);
            r.girth = body.girth;
            r.volume_l = body.volume_l;
            r.traits = sample_traits(rng, body);
            const Breather breather(tmpl, body, r.traits);
            r.plans = plan_scans(rng, r.traits, o, r.trial_s);
            for (const ScanPlan& p : r.plans) {
                if (stop) return;
                BreathScan scan = breather.breathe(p.target);
                std::string idx = std::to_string(p.index + 1);
                if (idx.size() < 2) idx = "0" + idx;
                const std::string file = "scans/" + r.id + "_" + kTrialNames[p.trial] + "_" + idx + ".ply";
                const auto ply = encode_ply(scan.positions, o.scan_faces ? &tmpl.mesh.triangles : nullptr);
                r.bytes += ply.size();
                if (Status s = write_file_atomic(tmp + "/" + file, ply); !s) {
                    r.status = s;
                    stop = true;
                    return;
                }
                scan.positions.clear();
                scan.positions.shrink_to_fit();
                r.scans.push_back(std::move(scan));
                r.files.push_back(file);
                ++done;
                report(r.id.c_str());
            }
        }
    };
    int threads = o.threads > 0 ? o.threads : (int)std::max(1u, std::thread::hardware_concurrency());
    threads = std::min(threads, o.subjects);
    std::vector<std::thread> pool;
    for (int k = 1; k < threads; ++k) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
    for (const SubjectResult& r : subjects)
        if (!r.status) return fail(r.status);
    if (stop) return fail(Status::error("synth: cancelled"));
    // Manifest (what learn reads) and ground truth (what only tests read).
    json manifest;
    manifest["template"] = "template.ply";
    std::vector<std::string> part_names;
    for (int p = 0; p < PART_COUNT; ++p) part_names.push_back(part_name(p));
    manifest["parts"] = {{"names", part_names}, {"triangle_labels", tmpl.face_part}};
    manifest["regions"] = tmpl.face_region;
    std::vector<uint32_t> anchor;  // the soles: a Poisson solve holds the feet on the floor
    for (uint32_t v = 0; v < tmpl.mesh.positions.size(); ++v)
        if (tmpl.mesh.positions[v].y < 0.004) anchor.push_back(v);
    manifest["anchor"] = anchor;
    json scans = json::array(), gt_scans = json::array(), gt_trials = json::array(), subj = json::array(), gt_subj = json::array();
    for (const SubjectResult& r : subjects) {
        subj.push_back({{"id", r.id}, {"sex", sex_name(r.shape.sex)}, {"height_m", r.shape.height_m}, {"bmi", r.shape.bmi}});
        gt_subj.push_back({{"id", r.id}, {"shape", shape_json(r.shape)}, {"girth", r.girth}, {"rest_volume_l", r.volume_l},
                           {"traits", traits_json(r.traits)}});
        for (size_t k = 0; k < r.scans.size(); ++k) {
            const ScanPlan& p = r.plans[k];
            const BreathScan& s = r.scans[k];
            scans.push_back({{"file", r.files[k]}, {"subject", r.id}, {"sex", sex_name(r.shape.sex)}, {"trial", kTrialNames[p.trial]}});
            gt_scans.push_back({{"file", r.files[k]}, {"subject", r.id}, {"trial", kTrialNames[p.trial]},
                                {"v_l", p.target.v_l}, {"s", p.target.s},
                                {"achieved_volume_change_l", s.volume_change_l}, {"achieved_chest_change_l", s.chest_change_l},
                                {"achieved_stomach_change_l", s.stomach_change_l}, {"achieved_chest_share", s.chest_share},
                                {"chest_amplitude", s.chest_amplitude}, {"stomach_amplitude", s.stomach_amplitude},
                                {"pose", pose_json(s.pose)}, {"noise_seed", p.target.seed}});
        }
        // Per trial: its drawn type s, and s_fit, the type of the trial's least-squares line
        // (eq. 7) through the generator's achieved volume changes: the slope of the chest change
        // over the slope of the torso (chest + stomach) change, both against the mesh's
        // volume change. A learner that recovers the trial's linear model exactly and measures
        // it with chest_share (template_mesh.hpp) finds s_fit.
        for (int trial = 0; trial < 5; ++trial) {
            std::vector<size_t> ks;
            for (size_t k = 0; k < r.scans.size(); ++k)
                if (r.plans[k].trial == trial) ks.push_back(k);
            if (ks.empty()) continue;
            double mv = 0, mc = 0, mt = 0;
            for (size_t k : ks) {
                const BreathScan& b = r.scans[k];
                mv += b.volume_change_l / ks.size(), mc += b.chest_change_l / ks.size();
                mt += (b.chest_change_l + b.stomach_change_l) / ks.size();
            }
            double sc = 0, st = 0;
            for (size_t k : ks) {
                const BreathScan& b = r.scans[k];
                sc += (b.volume_change_l - mv) * (b.chest_change_l - mc);
                st += (b.volume_change_l - mv) * (b.chest_change_l + b.stomach_change_l - mt);
            }
            json e = {{"subject", r.id}, {"trial", kTrialNames[trial]}, {"scans", ks.size()}, {"s", r.trial_s[trial]}};
            e["s_fit"] = st != 0 ? json(sc / st) : json(nullptr);
            gt_trials.push_back(e);
        }
        total_bytes += r.bytes;
    }
    manifest["scans"] = scans;
    manifest["generator"] = "pneuma-bake synth (procedural template, physiological breathing generator)";
    manifest["seed"] = o.seed;
    manifest["subjects"] = subj;
    manifest["template_name"] = tmpl.name;
    json gt;
    gt["note"] = "Ground truth of the synthetic corpus: true lung volume change v (litres from rest), chest share s (chest / (chest + stomach) volume change of the closed torso regions), pose and shape, per scan, trial and subject. learn never reads this file.";
    gt["seed"] = o.seed;
    gt["subjects"] = gt_subj;
    gt["scans"] = gt_scans;
    gt["trials"] = gt_trials;
    const std::string mtext = manifest.dump(1, ' ', false, nlohmann::json::error_handler_t::replace), gtext = gt.dump(1, ' ', false, nlohmann::json::error_handler_t::replace);
    total_bytes += mtext.size() + gtext.size();
    if (Status s = write_file_atomic(tmp + "/ground_truth.json", gtext); !s) return fail(s);
    if (Status s = write_file_atomic(tmp + "/manifest.json", mtext); !s) return fail(s);
    if (fs::exists(dir, ec)) fs::remove(dir, ec);  // empty (checked above)
    fs::rename(tmp, dir, ec);
    if (ec) return fail(Status::error(dir + ": cannot move the finished corpus into place: " + ec.message()));
    o.progress.report(1.0f, "done");
    if (summary) {
        summary->scans = total_scans;
        summary->bytes = total_bytes;
        summary->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    return {};
}

Status read_synth_ground_truth(const std::string& dir, SynthGroundTruth& out) {
    const std::string path = dir + "/ground_truth.json";
    AlignedBytes bytes;
    if (Status s = read_file(path, bytes); !s) return s;
    out = SynthGroundTruth{};
    try {
        const json gt = json::parse(std::string((const char*)bytes.data(), bytes.size()));
        out.seed = gt.at("seed").get<uint64_t>();
        for (const json& j : gt.at("subjects")) {
            SynthSubjectTruth t;
            t.id = j.at("id").get<std::string>();
            const json& sh = j.at("shape");
            t.shape.sex = sh.at("sex").get<std::string>() == "female" ? BodySex::female : BodySex::male;
            t.shape.height_m = sh.at("height_m");
            t.shape.bmi = sh.at("bmi");
            t.shape.muscularity = sh.at("muscularity");
            t.shape.leg_length = sh.at("leg_length");
            t.shape.arm_length = sh.at("arm_length");
            t.shape.shoulder_width = sh.at("shoulder_width");
            t.shape.hip_width = sh.at("hip_width");
            t.shape.bust = sh.at("bust");
            const json& tr = j.at("traits");
            BreathingTraits& b = t.traits;
            b.age = tr.at("age"), b.vital_capacity_l = tr.at("vital_capacity_l"), b.erv_l = tr.at("erv_l"), b.ic_l = tr.at("ic_l");
            b.tidal_l = tr.at("tidal_l"), b.normal_share = tr.at("normal_share"), b.pump = tr.at("pump");
            b.belly_peak = tr.at("belly_peak"), b.belly_lateral = tr.at("belly_lateral");
            b.kyphosis_range_deg = tr.at("kyphosis_range_deg"), b.shoulder_rise_m = tr.at("shoulder_rise_m");
            b.rock_deg_per_l = tr.at("rock_deg_per_l"), b.drift_deg = tr.at("drift_deg"), b.noise_mm = tr.at("noise_mm");
            t.rest_volume_l = j.at("rest_volume_l");
            out.subjects.push_back(std::move(t));
        }
        for (const json& j : gt.at("scans")) {
            SynthScanTruth t;
            t.file = j.at("file").get<std::string>(), t.subject = j.at("subject").get<std::string>(), t.trial = j.at("trial").get<std::string>();
            t.v_l = j.at("v_l"), t.s = j.at("s");
            t.volume_change_l = j.at("achieved_volume_change_l"), t.chest_change_l = j.at("achieved_chest_change_l");
            t.stomach_change_l = j.at("achieved_stomach_change_l"), t.chest_share = j.at("achieved_chest_share");
            out.scans.push_back(std::move(t));
        }
        for (const json& j : gt.at("trials")) {
            SynthTrialTruth t;
            t.subject = j.at("subject").get<std::string>(), t.trial = j.at("trial").get<std::string>(), t.scans = j.at("scans"), t.s = j.at("s");
            t.s_fit = j.at("s_fit").is_null() ? NAN : j.at("s_fit").get<double>();
            out.trials.push_back(std::move(t));
        }
    } catch (const std::exception& e) {
        return Status::error(path + ": " + e.what());
    }
    return {};
}

}  // namespace pneuma::baker
