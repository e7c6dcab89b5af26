// The synthetic corpus on disk (manifest contract with `learn`, PLY files, ground truth,
// determinism, crash safety), the pictures, and user templates (OBJ import).
#include <doctest/doctest.h>

#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "ci.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/mesh_import.hpp"
#include "pneuma/baker/pictures.hpp"
#include "pneuma/baker/shape_space.hpp"
#include "pneuma/baker/synth_corpus.hpp"

using namespace pneuma::baker;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string temp_dir(const std::string& name) {
    const fs::path p = fs::temp_directory_path() / ("pneuma_body_test_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(p);
    return p.string();
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

SynthOptions small_options(uint64_t seed) {
    SynthOptions o;
    o.subjects = 2;
    o.scans_per_trial = 2;
    o.extremes = 1;
    o.seed = seed;
    return o;
}

}  // namespace

TEST_CASE("corpus: manifest, template and scans follow the documented format, ground truth matches the meshes") {
    const RiggedBody& t = default_template();
    const std::string dir = temp_dir("format");
    SynthSummary sum;
    const Status st = write_synthetic_corpus(t, small_options(3), dir, &sum);
    REQUIRE_MESSAGE(st.ok(), st.message());
    CHECK(sum.scans == 2 * (3 * 2 + 2 * 1));
    CHECK(!fs::exists(dir + ".partial"));
    const json m = json::parse(slurp(dir + "/manifest.json"));
    CHECK(m["template"] == "template.ply");
    REQUIRE(m["parts"]["names"].size() == PART_COUNT);
    CHECK(m["parts"]["names"][0] == "head");
    REQUIRE(m["parts"]["triangle_labels"].size() == t.mesh.triangles.size());
    REQUIRE(m["regions"].size() == t.mesh.triangles.size());
    for (size_t f = 0; f < t.mesh.triangles.size(); ++f) {
        REQUIRE(m["parts"]["triangle_labels"][f].get<int>() == t.face_part[f]);
        REQUIRE(m["regions"][f].get<int>() == t.face_region[f]);
    }
    REQUIRE(m["anchor"].is_array());
    CHECK(m["anchor"].size() > 20);
    for (const auto& a : m["anchor"]) CHECK(t.mesh.positions[a.get<uint32_t>()].y < 0.005);
    // Template PLY: positions (float) and faces.
    TriMesh tm;
    REQUIRE(read_ply_mesh(dir + "/template.ply", tm).ok());
    REQUIRE(tm.positions.size() == t.mesh.positions.size());
    REQUIRE(tm.triangles.size() == t.mesh.triangles.size());
    CHECK(tm.triangles[123] == t.mesh.triangles[123]);
    CHECK(std::fabs(tm.positions[77].x - t.mesh.positions[77].x) < 1e-6);
    // Scans: one entry per file, subjects and trials as documented; ground truth per scan.
    const json gt = json::parse(slurp(dir + "/ground_truth.json"));
    REQUIRE(m["scans"].size() == sum.scans);
    REQUIRE(gt["scans"].size() == sum.scans);
    std::map<std::string, int> trials;
    const auto regions = breathing_regions(t);
    for (size_t k = 0; k < m["scans"].size(); ++k) {
        const json& e = m["scans"][k];
        const std::string trial = e["trial"];
        ++trials[trial];
        CHECK((e["sex"] == "male" || e["sex"] == "female"));
        CHECK((e["subject"] == "s01" || e["subject"] == "s02"));
        CHECK(e.size() == 4);  // file, subject, sex, trial: nothing about v or s
        CHECK(gt["scans"][k]["file"] == e["file"]);
        TriMesh scan;
        REQUIRE(read_ply_mesh(dir + "/" + e["file"].get<std::string>(), scan).ok());
        REQUIRE(scan.positions.size() == t.mesh.positions.size());
        CHECK(scan.triangles.empty());
        if (k == 0 || trial == "full_inhale") {
            // The file's mesh has the ground-truth volume change (float rounding aside).
            TriMesh first;
            const json& g = gt["scans"][k];
            const std::string subject = e["subject"];
            int si = subject == "s01" ? 0 : 1;
            ShapeParams p;
            const json& sh = gt["subjects"][si]["shape"];
            p.sex = sh["sex"] == "female" ? BodySex::female : BodySex::male;
            p.height_m = sh["height_m"];
            p.bmi = sh["bmi"];
            p.muscularity = sh["muscularity"];
            p.leg_length = sh["leg_length"];
            p.arm_length = sh["arm_length"];
            p.shoulder_width = sh["shoulder_width"];
            p.hip_width = sh["hip_width"];
            p.bust = sh["bust"];
            const ShapedBody rest = make_body(t, p);
            const double dv = (mesh_volume(scan.positions, t.mesh.triangles) - mesh_volume(rest.positions, t.mesh.triangles)) * 1000;
            // Chest share: chest / (chest + stomach) change of the closed regions (template_mesh.hpp).
            const double dc = (capped_region_volume(regions[0], scan.positions, t.mesh.triangles) -
                               capped_region_volume(regions[0], rest.positions, t.mesh.triangles)) * 1000;
            const double ds = (capped_region_volume(regions[1], scan.positions, t.mesh.triangles) -
                               capped_region_volume(regions[1], rest.positions, t.mesh.triangles)) * 1000;
            const double v = g["v_l"], s = g["s"];
            INFO(e["file"].get<std::string>() << ": v " << v << " measured " << dv << ", s " << s << " measured " << dc / (dc + ds));
            CHECK(std::fabs(dv - v) < 0.01 * std::fabs(v) + 2e-4);
            CHECK(std::fabs(dc / (dc + ds) - s) < 0.02);
            CHECK(std::fabs(g["achieved_chest_share"].get<double>() - dc / (dc + ds)) < 1e-3);
        }
    }
    CHECK(trials["normal"] == 4);
    CHECK(trials["chest"] == 4);
    CHECK(trials["stomach"] == 4);
    CHECK(trials["full_inhale"] == 2);
    CHECK(trials["full_exhale"] == 2);
    // Trials differ the way they should: chest trials have high chest share, stomach trials a
    // lower one than their subject's quiet breathing (by at least a fifth of the way to 0.02).
    std::map<std::string, double> normal_share;
    for (const auto& g : gt["trials"])
        if (g["trial"] == "normal") normal_share[g["subject"].get<std::string>()] = g["s"].get<double>();
    REQUIRE(normal_share.size() == 2);
    for (const auto& g : gt["scans"]) {
        if (g["trial"] == "chest") CHECK(g["s"].get<double>() > 0.7);
        if (g["trial"] == "stomach") CHECK(g["s"].get<double>() < normal_share[g["subject"].get<std::string>()] - 0.05);
        if (g["trial"] == "full_exhale") CHECK(g["v_l"].get<double>() < -0.5);
        if (g["trial"] == "full_inhale") CHECK(g["v_l"].get<double>() > 1.5);
    }
    // The same ground truth through read_synth_ground_truth, with one type per trial.
    SynthGroundTruth truth;
    REQUIRE(read_synth_ground_truth(dir, truth).ok());
    REQUIRE(truth.scans.size() == sum.scans);
    CHECK(truth.subjects.size() == 2);
    CHECK(truth.trials.size() == 10);  // 2 subjects x 5 trials
    CHECK(truth.subjects[1].traits.noise_mm == gt["subjects"][1]["traits"]["noise_mm"].get<double>());
    for (const SynthTrialTruth& tr : truth.trials) {
        double mean = 0;
        for (const SynthScanTruth& sc : truth.scans)
            if (sc.subject == tr.subject && sc.trial == tr.trial) mean += sc.s / tr.scans;
        INFO(tr.subject << " " << tr.trial << ": s " << tr.s << ", mean of its scans " << mean << ", s_fit " << tr.s_fit);
        CHECK(std::fabs(mean - tr.s) < 0.05);  // scans vary around the trial's type by 0.02 SD
        CHECK(std::isfinite(tr.s_fit) == (tr.scans >= 2));
    }
    for (const SynthScanTruth& sc : truth.scans) CHECK(std::fabs(sc.chest_share - sc.s) < 0.02);
    const Status missing = read_synth_ground_truth(dir + "/nope", truth);
    CHECK(!missing.ok());
    CHECK(missing.message().find("ground_truth.json") != std::string::npos);
    fs::remove_all(dir);
}

TEST_CASE("corpus: the same seed gives the same bytes with any thread count, another seed differs") {
    const RiggedBody& t = default_template();
    const std::string a = temp_dir("det_a"), b = temp_dir("det_b"), c = temp_dir("det_c");
    SynthOptions oa = small_options(9), ob = small_options(9), oc = small_options(10);
    oa.threads = 1;
    ob.threads = 2;
    REQUIRE(write_synthetic_corpus(t, oa, a).ok());
    REQUIRE(write_synthetic_corpus(t, ob, b).ok());
    REQUIRE(write_synthetic_corpus(t, oc, c).ok());
    size_t files = 0;
    for (const auto& e : fs::recursive_directory_iterator(a)) {
        if (!e.is_regular_file()) continue;
        const std::string rel = fs::relative(e.path(), a).string();
        INFO(rel);
        CHECK(slurp(e.path().string()) == slurp(b + "/" + rel));
        ++files;
    }
    CHECK(files == 3 + 16);
    CHECK(slurp(a + "/scans/s01_normal_01.ply") != slurp(c + "/scans/s01_normal_01.ply"));
    fs::remove_all(a);
    fs::remove_all(b);
    fs::remove_all(c);
}

TEST_CASE("corpus: refuses a non-empty output directory and bad options, leaving nothing behind") {
    const RiggedBody& t = default_template();
    const std::string dir = temp_dir("busy");
    fs::create_directories(dir);
    { std::ofstream(dir + "/keep.txt") << "x"; }
    Status s = write_synthetic_corpus(t, small_options(1), dir);
    CHECK(!s.ok());
    CHECK(s.message().find(dir) != std::string::npos);
    CHECK(fs::exists(dir + "/keep.txt"));
    CHECK(!fs::exists(dir + "/manifest.json"));
    SynthOptions bad = small_options(1);
    bad.subjects = 0;
    s = write_synthetic_corpus(t, bad, dir + "_x");
    CHECK(!s.ok());
    CHECK(s.message().find("subjects") != std::string::npos);
    // Cancelling through the progress callback removes the partial corpus.
    SynthOptions cancel = small_options(1);
    cancel.progress.fn = [](void*, float f, const char*) { return f < 0.3f; };
    s = write_synthetic_corpus(t, cancel, dir + "_c");
    CHECK(!s.ok());
    CHECK(!fs::exists(dir + "_c"));
    CHECK(!fs::exists(dir + "_c.partial"));
    fs::remove_all(dir);
}

TEST_CASE("PLY reader: binary and ASCII, errors name the file and line") {
    const std::string dir = temp_dir("ply");
    fs::create_directories(dir);
    const std::vector<Vec3> p{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const std::vector<Triangle> f{{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    REQUIRE(write_file_atomic(dir + "/t.ply", encode_ply(p, &f)).ok());
    TriMesh m;
    REQUIRE(read_ply_mesh(dir + "/t.ply", m).ok());
    CHECK(m.positions.size() == 4);
    CHECK(m.triangles == f);
    CHECK(mesh_volume(m.positions, m.triangles) == doctest::Approx(1.0 / 6));
    REQUIRE(write_file_atomic(dir + "/a.ply", std::string("ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
                                                           "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")).ok());
    REQUIRE(read_ply_mesh(dir + "/a.ply", m).ok());
    CHECK(m.triangles.size() == 1);
    REQUIRE(write_file_atomic(dir + "/b.ply", std::string("ply\nformat binary_big_endian 1.0\nend_header\n")).ok());
    Status s = read_ply_mesh(dir + "/b.ply", m);
    CHECK(!s.ok());
    CHECK(s.message().find("b.ply:2") != std::string::npos);
    // A hostile count is refused before anything is allocated for it.
    REQUIRE(write_file_atomic(dir + "/h.ply", std::string("ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\n"
                                                           "property float y\nproperty float z\nend_header\n")).ok());
    s = read_ply_mesh(dir + "/h.ply", m);
    CHECK(!s.ok());
    CHECK(s.message().find("truncated") != std::string::npos);
    auto bytes = encode_ply(p, &f);
    bytes.resize(bytes.size() - 5);  // truncated faces
    REQUIRE(write_file_atomic(dir + "/c.ply", bytes).ok());
    s = read_ply_mesh(dir + "/c.ply", m);
    CHECK(!s.ok());
    CHECK(s.message().find("truncated") != std::string::npos);
    fs::remove_all(dir);
}

TEST_CASE("pictures: template, parts, regions, subjects and chest-versus-stomach heat maps as PNG") {
    const RiggedBody& t = default_template();
    const std::string dir = temp_dir("pics");
    PictureOptions o;
    o.subjects = 2;
    o.height_px = 300;
    std::vector<std::string> files;
    const Status s = write_pictures(t, o, dir, &files);
    REQUIRE_MESSAGE(s.ok(), s.message());
    CHECK(files.size() == 8);
    for (const std::string& f : files) {
        const std::string b = slurp(f);
        REQUIRE(b.size() > 1000);
        CHECK(b.substr(1, 3) == "PNG");
    }
    fs::remove_all(dir);
}

TEST_CASE("any template: MakeHuman base.obj (body group) is imported, rigged, shaped and breathes") {
    const std::string path = std::string(PNEUMA_SHARED_DATA) + "/makehuman/3dobjs/base.obj";
    if (!fs::exists(path)) return pneuma_test::skip(path + " is absent (../shared/data is optional outside CI)");
    RiggedBody b;
    const Status s = import_template(path, TemplateImportOptions{}, b);
    REQUIRE_MESSAGE(s.ok(), s.message());
    // Body part only: vertices 0-13379 (faces 0-13377 are quads, fanned into 2 triangles each).
    CHECK(b.mesh.positions.size() >= 13380);
    const TopologyReport r = check_topology(b.mesh.positions.size(), b.mesh.triangles);
    INFO(r.summary());
    CHECK(r.closed());
    CHECK(r.manifold());
    CHECK(r.oriented());
    // Decimetres detected: a 1.5-1.9 m person.
    CHECK(b.landmarks.stature > 1.5);
    CHECK(b.landmarks.stature < 1.9);
    std::array<int, PART_COUNT> count{};
    for (uint8_t p : b.face_part) ++count[p];
    int present = 0;
    for (int c : count) present += c > 0;
    INFO("MakeHuman parts present: " << present << " of 19");
    CHECK(present == PART_COUNT);
    const auto regions = breathing_regions(b);
    const double vc = capped_region_volume(regions[0], b.mesh.positions, b.mesh.triangles);
    const double vs = capped_region_volume(regions[1], b.mesh.positions, b.mesh.triangles);
    CHECK(vc / vs == doctest::Approx(1.0).epsilon(0.05));
    ShapeParams p;
    p.sex = BodySex::female;
    p.height_m = 1.65;
    p.bmi = 23;
    const ShapedBody body = make_body(b, p);
    CHECK(std::fabs(body.volume_l - target_volume_l(p)) < 0.05 * target_volume_l(p));
    Rng rng(1);
    const Breather br(b, body, sample_traits(rng, body));
    const BreathScan scan = br.breathe({1.0, 0.6, 7, true});
    const double dv = br.volume_l(scan.positions) - br.volume_l(body.positions);
    const double share = chest_share(br.torso_volumes_l(body.positions), br.torso_volumes_l(scan.positions));
    CHECK(dv == doctest::Approx(1.0).epsilon(0.01));
    CHECK(share == doctest::Approx(0.6).epsilon(0.02 / 0.6));
    // A corpus on this template: its template.ply is the imported mesh, scans in its order.
    const std::string dir = temp_dir("mh");
    SynthOptions o;
    o.subjects = 1;
    o.scans_per_trial = 1;
    o.extremes = 1;
    REQUIRE(write_synthetic_corpus(b, o, dir).ok());
    TriMesh tm, scan_mesh;
    REQUIRE(read_ply_mesh(dir + "/template.ply", tm).ok());
    CHECK(tm.positions.size() == b.mesh.positions.size());
    const json m = json::parse(slurp(dir + "/manifest.json"));
    CHECK(m["scans"].size() == 5);
    CHECK(m["template_name"] == "base.obj");
    REQUIRE(read_ply_mesh(dir + "/" + m["scans"][0]["file"].get<std::string>(), scan_mesh).ok());
    CHECK(scan_mesh.positions.size() == b.mesh.positions.size());
    fs::remove_all(dir);
}

TEST_CASE("any template: OBJ errors name the file and line") {
    const std::string dir = temp_dir("obj");
    fs::create_directories(dir);
    REQUIRE(write_file_atomic(dir + "/bad.obj", std::string("v 0 0 0\nv 1 0 0\nf 1 2 x\n")).ok());
    RiggedBody b;
    Status s = import_template(dir + "/bad.obj", TemplateImportOptions{}, b);
    CHECK(!s.ok());
    CHECK(s.message().find("bad.obj:3") != std::string::npos);
    REQUIRE(write_file_atomic(dir + "/tiny.obj", std::string("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")).ok());
    s = import_template(dir + "/tiny.obj", TemplateImportOptions{}, b);
    CHECK(!s.ok());
    s = import_template(dir + "/x.glb", TemplateImportOptions{}, b);
    CHECK(!s.ok());
    fs::remove_all(dir);
}

TEST_CASE("pneuma-bake synth: progress bar on stderr, corpus on disk, clear errors") {
    const std::string dir = temp_dir("cli");
    const std::string exe = PNEUMA_BAKE_EXE;
    const std::string err = dir + ".stderr";
    const std::string cmd = exe + " synth --subjects 2 --scans-per-trial 1 --extremes 1 --seed 4 --out " + dir + " 2> " + err;
    REQUIRE(std::system(cmd.c_str()) == 0);
    const std::string bar = slurp(err);
    CHECK(bar.find("100%") != std::string::npos);
    CHECK(bar.find("[###") != std::string::npos);
    CHECK(fs::exists(dir + "/manifest.json"));
    CHECK(json::parse(slurp(dir + "/manifest.json"))["scans"].size() == 2 * 5);
    // The same output directory again: refused with its name, exit code 1.
    const std::string again = exe + " synth --subjects 1 --out " + dir + " --quiet 2> " + err;
    CHECK(WEXITSTATUS(std::system(again.c_str())) == 1);
    CHECK(slurp(err).find(dir) != std::string::npos);
    // A bad command line: exit code 2, the option named.
    const std::string bad = exe + " synth --subjects zero --out " + dir + "_b 2> " + err;
    CHECK(WEXITSTATUS(std::system(bad.c_str())) == 2);
    CHECK(slurp(err).find("--subjects") != std::string::npos);
    fs::remove_all(dir);
    fs::remove(err);
}

TEST_CASE("any template: a GLB body (node scale to centimetres, welded seams) is imported and rigged") {
    const RiggedBody& t = default_template();
    // A GLB of the default body: positions in metres, the node scales them to centimetres, and
    // the first 100 vertices are duplicated (as an exporter splits them at a UV seam).
    const size_t nv = t.mesh.positions.size(), dup = 100;
    std::vector<float> pos;
    for (size_t i = 0; i < nv + dup; ++i) {
        const Vec3& p = t.mesh.positions[i < nv ? i : i - nv];
        pos.insert(pos.end(), {float(p.x), float(p.y), float(p.z)});
    }
    std::vector<uint32_t> idx;
    for (const Triangle& tri : t.mesh.triangles)
        for (uint32_t v : tri) idx.push_back(v < dup && (&tri - t.mesh.triangles.data()) % 2 ? uint32_t(nv + v) : v);
    std::vector<uint8_t> bin(pos.size() * 4 + idx.size() * 4);
    std::memcpy(bin.data(), pos.data(), pos.size() * 4);
    std::memcpy(bin.data() + pos.size() * 4, idx.data(), idx.size() * 4);
    json doc = {{"asset", {{"version", "2.0"}}},
                {"scene", 0},
                {"scenes", {{{"nodes", {0}}}}},
                {"nodes", {{{"mesh", 0}, {"scale", {100.0, 100.0, 100.0}}}}},
                {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
                {"buffers", {{{"byteLength", bin.size()}}}},
                {"bufferViews", {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", pos.size() * 4}},
                                 {{"buffer", 0}, {"byteOffset", pos.size() * 4}, {"byteLength", idx.size() * 4}}}},
                {"accessors", {{{"bufferView", 0}, {"componentType", 5126}, {"count", nv + dup}, {"type", "VEC3"}},
                               {{"bufferView", 1}, {"componentType", 5125}, {"count", idx.size()}, {"type", "SCALAR"}}}}};
    std::string js = doc.dump();
    while (js.size() % 4) js += ' ';
    std::vector<uint8_t> glb;
    auto u32 = [&](uint32_t v) { for (int i = 0; i < 4; ++i) glb.push_back(uint8_t(v >> (8 * i))); };
    glb.insert(glb.end(), {'g', 'l', 'T', 'F'});
    u32(2);
    u32(uint32_t(12 + 8 + js.size() + 8 + bin.size()));
    u32(uint32_t(js.size()));
    u32(0x4E4F534A);
    glb.insert(glb.end(), js.begin(), js.end());
    u32(uint32_t(bin.size()));
    u32(0x004E4942);
    glb.insert(glb.end(), bin.begin(), bin.end());
    const std::string dir = temp_dir("glb");
    fs::create_directories(dir);
    REQUIRE(write_file_atomic(dir + "/body.glb", glb).ok());
    TriMesh m;
    REQUIRE(read_gltf_mesh(dir + "/body.glb", m).ok());
    CHECK(m.positions.size() == nv);  // the seam duplicates are welded
    CHECK(std::fabs(m.positions[5].y - 100 * t.mesh.positions[5].y) < 1e-3);
    RiggedBody b;
    const Status s = import_template(dir + "/body.glb", TemplateImportOptions{}, b);
    REQUIRE_MESSAGE(s.ok(), s.message());
    CHECK(b.landmarks.stature == doctest::Approx(t.landmarks.stature).epsilon(1e-3));  // centimetres detected
    std::array<int, PART_COUNT> count{};
    for (uint8_t p : b.face_part) ++count[p];
    for (int p = 0; p < PART_COUNT; ++p) {
        INFO(part_name(p));
        CHECK(count[p] > 0);
    }
    // Truncated file: clear error naming it.
    glb.resize(glb.size() - 50);
    REQUIRE(write_file_atomic(dir + "/cut.glb", glb).ok());
    const Status bad = read_gltf_mesh(dir + "/cut.glb", m);
    CHECK(!bad.ok());
    CHECK(bad.message().find("cut.glb") != std::string::npos);
    fs::remove_all(dir);
}
