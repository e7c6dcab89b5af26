// Issue 9 parts 3 and 4 (docs/reliability.md): no data loss and bounded resources.
//  - The kill test: `pneuma-bake bake` and `pneuma-bake learn` run as child processes and are
//    killed (SIGKILL) at seeded random points spanning the run, and right when a temporary
//    file appears (during a write). Every output path then holds the old file, byte for byte, or
//    a complete new one; temporary files left behind are only the writer's own uniquely named
//    `NAME.tmp-XXXXXX`, which no later run reads or trips on.
//  - Output directories are never wiped: an unrelated file beside the outputs survives.
//  - A partly unreadable corpus: learn stops with the list of bad scans; --skip-bad learns the rest.
//  - Huge or absurd inputs: refused with a message naming the limit, in little memory.
#include <doctest/doctest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "corpus_fixture.hpp"
#include "gltf_validator.hpp"
#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/character.hpp"
#include "pneuma/baker/corpus.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/mesh_import.hpp"
#include "pneuma/baker/mesh_io.hpp"
#include "pneuma/baker/model_file.hpp"
#include "pneuma/pneuma.h"
#include "temp_dir.hpp"

extern char** environ;

using namespace pneuma::baker;
namespace fs = std::filesystem;
using pneuma_test::TempDir;

namespace {

// Peak-RSS bounds hold for the plain builds; under AddressSanitizer (shadow memory, a 256 MB
// quarantine of freed blocks) the numbers are only reported.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kCheckRss = false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kCheckRss = false;
#else
constexpr bool kCheckRss = true;
#endif
#else
constexpr bool kCheckRss = true;
#endif

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void put(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }
bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

// ---- Child processes: pneuma-bake with its output in a log file ----------------------------

pid_t spawn_tool(const std::vector<std::string>& args, const std::string& log) {
    std::vector<std::string> argv_s = {PNEUMA_BAKE_EXE};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    REQUIRE(rc == 0);
    return pid;
}

struct Exit {
    bool exited = false;
    int code = -1;
    int signal = 0;
    long max_rss_kib = 0;  // run_tool only: the child's own peak (VmHWM), sampled every millisecond
};

Exit wait_child(pid_t pid) {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
    Exit e;
    e.exited = WIFEXITED(status);
    e.code = e.exited ? WEXITSTATUS(status) : -1;
    e.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    return e;
}

// The peak resident set of a running child, read from /proc until it exits. (getrusage's
// ru_maxrss would not do: posix_spawn's vfork makes it count the test process's own peak.)
long sample_peak_rss_kib(pid_t pid) {
    long peak = 0;
    const std::string status_path = "/proc/" + std::to_string(pid) + "/status";
    for (;;) {
        siginfo_t info{};
        if (::waitid(P_PID, pid_t(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid != 0) break;
        std::ifstream in(status_path);
        for (std::string line; std::getline(in, line);)
            if (line.rfind("VmHWM:", 0) == 0) peak = std::max(peak, std::atol(line.c_str() + 6));
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return peak;
}

struct Run {
    Exit exit;
    std::string out;
    double seconds = 0;
};
Run run_tool(const std::vector<std::string>& args, const std::string& log) {
    const auto t0 = std::chrono::steady_clock::now();
    Run r;
    const pid_t pid = spawn_tool(args, log);
    const long peak = sample_peak_rss_kib(pid);
    r.exit = wait_child(pid);
    r.exit.max_rss_kib = peak;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.out = slurp(log);
    return r;
}

// ---- Output files: what is there, and is each one complete ---------------------------------

// Every regular file under `dir` (relative path -> bytes).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
    std::map<std::string, std::string> m;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) m[fs::relative(e.path(), dir).string()] = slurp(e.path().string());
    return m;
}

bool is_temporary(const std::string& name) {
    const size_t at = name.rfind(".tmp-");
    return at != std::string::npos && name.size() == at + 5 + 6;  // NAME.tmp-XXXXXX (mkstemp)
}

// Whether a temporary file exists anywhere under `dir` now (files come and go meanwhile).
bool has_temporary(const fs::path& dir) {
    std::error_code ec;
    for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
        if (is_temporary(it->path().filename().string())) return true;
    return false;
}

bool ends_with(const std::string& s, const std::string& tail) {
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// A complete file of the kind its name says (what a reader of that format would accept).
std::string incomplete_reason(const std::string& name, const std::string& bytes) {
    if (bytes.empty()) return "empty";
    if (ends_with(name, ".pnb")) {
        AlignedBytes b(bytes.data(), bytes.size());
        pn_baked baked;
        return pn_baked_load(b.data(), b.size(), &baked) == PN_OK ? "" : "pn_baked_load fails";
    }
    if (ends_with(name, ".pnml")) {
        LearnedModel m;
        const Status s = read_model(std::span<const uint8_t>((const uint8_t*)bytes.data(), bytes.size()), name, m);
        return s ? "" : s.message();
    }
    if (ends_with(name, ".json")) return nlohmann::json::accept(bytes) ? "" : "not complete JSON";
    if (ends_with(name, ".svg")) return contains(bytes.substr(bytes.size() > 16 ? bytes.size() - 16 : 0), "</svg>") ? "" : "no </svg>";
    if (ends_with(name, ".png")) {
        static const char iend[] = "IEND\xae\x42\x60\x82";
        return bytes.compare(0, 4, "\x89PNG") == 0 && ends_with(bytes, std::string(iend, 8)) ? "" : "PNG without IEND";
    }
    if (ends_with(name, ".glb")) {
        uint32_t length = 0;
        if (bytes.size() >= 12) std::memcpy(&length, bytes.data() + 8, 4);
        return bytes.compare(0, 4, "glTF") == 0 && length == bytes.size() ? "" : "GLB length does not match";
    }
    if (ends_with(name, ".txt")) return ends_with(bytes, "\n") ? "" : "text without its last line";
    return "";
}

// Runs `args` (writing into `dir`) to completion once as the reference, then `kills` times
// from the `old` state: SIGKILL after a seeded delay in [0, 1.1 x the reference run's time],
// and `write_kills` times as soon as a temporary file appears under `dir`. After each kill
// every output is the old file or a complete new one (`exact` names: equal to the reference).
void kill_test(const std::string& what, const fs::path& dir, const std::vector<std::string>& args,
               const std::vector<std::string>& exact, int kills, int write_kills) {
    const std::map<std::string, std::string> old = snapshot(dir);
    REQUIRE(old.count("unrelated.txt"));
    const std::string log = (dir.parent_path() / (what + ".log")).string();
    const Run ref = run_tool(args, log);
    INFO(ref.out);
    REQUIRE(ref.exit.code == 0);
    const std::map<std::string, std::string> fresh = snapshot(dir);
    for (const auto& entry : fresh) {
        const std::string& name = entry.first;
        const std::string& bytes = entry.second;
        CHECK_MESSAGE(incomplete_reason(name, bytes).empty(), name);
        CHECK_MESSAGE(!is_temporary(name), name);
    }
    for (const std::string& e : exact) {
        REQUIRE(fresh.count(e));
        REQUIRE(old.count(e));
        REQUIRE_MESSAGE(old.at(e) != fresh.at(e), (e + ": the old file must differ from the new one for the test to mean something"));
    }
    auto restore_old = [&] {
        fs::remove_all(dir);
        fs::create_directories(dir);
        for (const auto& entry : old) {
            const std::string& name = entry.first;
            const std::string& bytes = entry.second;
            fs::create_directories((dir / name).parent_path());
            put((dir / name).string(), bytes);
        }
    };
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> when(0.0, 1.1 * ref.seconds);
    int killed = 0, caught_writing = 0, left_old = 0, left_new = 0, temps_left = 0;
    for (int k = 0; k < kills + write_kills; ++k) {
        restore_old();
        const bool at_write = k >= kills;
        const double delay = at_write ? 0.0 : when(rng);
        CAPTURE(k);
        CAPTURE(delay);
        const pid_t pid = spawn_tool(args, log);
        if (!at_write) {
            std::this_thread::sleep_for(std::chrono::duration<double>(delay));
        } else {
            // Poll for a temporary file (the writer's file before its rename), then kill.
            bool seen = false;
            while (!seen) {
                seen = has_temporary(dir);
                siginfo_t info{};
                if (::waitid(P_PID, pid_t(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid != 0) break;  // ended (reaped below)
            }
            caught_writing += seen;
        }
        ::kill(pid, SIGKILL);
        const Exit e = wait_child(pid);
        killed += e.signal == SIGKILL;
        if (e.signal != SIGKILL) CHECK_MESSAGE(e.code == 0, slurp(log));
        const std::map<std::string, std::string> now = snapshot(dir);
        CHECK(now.count("unrelated.txt"));
        bool all_old = true;
        for (const auto& entry : now) {
            const std::string& name = entry.first;
            const std::string& bytes = entry.second;
            CAPTURE(name);
            if (is_temporary(name)) {
                ++temps_left;
                continue;
            }
            const auto o = old.find(name);
            if (o != old.end() && o->second == bytes) continue;
            all_old = false;
            CHECK_MESSAGE(incomplete_reason(name, bytes).empty(), incomplete_reason(name, bytes));
            if (std::find(exact.begin(), exact.end(), name) != exact.end()) CHECK(bytes == fresh.at(name));
            CHECK(fresh.count(name));  // no file the complete run does not write
        }
        for (const auto& entry : old) CHECK_MESSAGE(now.count(entry.first), (entry.first + " vanished"));  // old or new, never none
        (all_old ? left_old : left_new)++;
    }
    MESSAGE(what << ": " << kills + write_kills << " runs, " << killed << " killed (" << caught_writing
                 << " while a temporary file existed), outputs left old in " << left_old << ", partly or wholly new in " << left_new
                 << ", " << temps_left << " temporary files left; reference run " << ref.seconds << " s");
    CHECK(killed >= kills / 4);     // the delays span the run: most kills land before it ends
    CHECK(caught_writing >= 1);     // at least one kill during a write
    // A later run over the leftovers (temporary files included) succeeds and writes the same.
    const Run again = run_tool(args, log);
    CHECK_MESSAGE(again.exit.code == 0, again.out);
    const std::map<std::string, std::string> after = snapshot(dir);
    for (const std::string& e : exact) CHECK(after.at(e) == fresh.at(e));
    CHECK(after.count("unrelated.txt"));
}

// The small fixture corpus (60 scans of 642 vertices).
void write_corpus(const std::string& dir, uint32_t subjects = 4, uint32_t scans_per_trial = 5) {
    pneuma_test::FixtureOptions o;
    o.rings = 32;
    o.ring_vertices = 20;
    o.subjects = subjects;
    o.scans_per_trial = scans_per_trial;
    pneuma_test::FixtureCorpus c(o);
    const Status s = c.write(dir);
    REQUIRE_MESSAGE(s.ok(), s.message());
}

std::string obj_of(const std::vector<float>& v, const std::vector<uint32_t>& t) {
    std::string s;
    char line[96];
    for (size_t i = 0; i + 2 < v.size(); i += 3) {
        std::snprintf(line, sizeof line, "v %.7f %.7f %.7f\n", v[i], v[i + 1], v[i + 2]);
        s += line;
    }
    for (size_t i = 0; i + 2 < t.size(); i += 3) {
        std::snprintf(line, sizeof line, "f %u %u %u\n", t[i] + 1, t[i + 1] + 1, t[i + 2] + 1);
        s += line;
    }
    return s;
}

}  // namespace

TEST_CASE("kill test: pneuma-bake learn killed at random points leaves the old model or the new one and never a partial one") {
    TempDir t;
    write_corpus(t / "corpus");
    const fs::path out = t.path / "out";
    fs::create_directories(out);
    put((out / "unrelated.txt").string(), "not Pneuma's\n");
    const std::string model = (out / "model.pnml").string();
    // The old outputs: a model with 4 components; the runs under test learn 8.
    const Run first = run_tool({"learn", t / "corpus", "--out", model, "--components", "4", "--quiet"}, t / "first.log");
    REQUIRE_MESSAGE(first.exit.code == 0, first.out);
    kill_test("learn", out, {"learn", t / "corpus", "--out", model, "--components", "8", "--quiet"}, {"model.pnml"}, 16, 4);
}

TEST_CASE("kill test: pneuma-bake bake killed at random points leaves the old asset or the new one and never a partial one") {
    TempDir t;
    SyntheticModelOptions so;
    so.segments = 12;
    const BreathingModelView body = make_synthetic_model(so);
    put(t / "body.obj", obj_of(body.vertices, body.triangles));
    put(t / "slow.csv", "time_s,s,v\n0,0.3,0\n2,0.3,1.0\n4,0.3,0\n");
    put(t / "deep.csv", "time_s,s,v\n0,0.6,0\n1.5,0.6,1.4\n3,0.6,0\n");
    const fs::path out = t.path / "out";
    fs::create_directories(out);
    put((out / "unrelated.txt").string(), "not Pneuma's\n");
    auto args = [&](const std::string& clip, const std::string& quantization_mm) {
        return std::vector<std::string>{"bake", "--model", "synthetic", "--character", t / "body.obj", "--out", (out / "body.pnb").string(),
                                        "--gltf", (out / "body.glb").string(), "--clip", clip, "--report", (out / "report").string(),
                                        "--quantization-mm", quantization_mm, "--quiet"};
    };
    // The old outputs: another clip and a coarser quantization.
    const Run first = run_tool(args(t / "slow.csv", "0.5"), t / "first.log");
    REQUIRE_MESSAGE(first.exit.code == 0, first.out);
    kill_test("bake", out, args(t / "deep.csv", "0.05"), {"body.pnb", "body.glb"}, 16, 4);
    pneuma_test::check_gltf_valid({(out / "body.glb").string()});  // what the last, unkilled run wrote
}

TEST_CASE("output directories are never wiped: synth and learn and bake keep an unrelated file beside their outputs") {
    TempDir t;
    write_corpus(t / "corpus", 3, 4);
    const fs::path out = t.path / "out";
    fs::create_directories(out / "model.pnml.report");
    put((out / "unrelated.txt").string(), "keep");
    put((out / "model.pnml.report" / "notes.txt").string(), "keep too");
    Run r = run_tool({"learn", t / "corpus", "--out", (out / "model.pnml").string(), "--components", "4", "--quiet"}, t / "l.log");
    REQUIRE_MESSAGE(r.exit.code == 0, r.out);
    SyntheticModelOptions so;
    so.segments = 30;
    const BreathingModelView body = make_synthetic_model(so);
    put(t / "body.obj", obj_of(body.vertices, body.triangles));
    r = run_tool({"bake", "--model", "synthetic", "--character", t / "body.obj", "--out", (out / "body.pnb").string(), "--report",
                  (out / "body_report").string(), "--quiet"},
                 t / "b.log");
    REQUIRE_MESSAGE(r.exit.code == 0, r.out);
    CHECK(slurp((out / "unrelated.txt").string()) == "keep");
    CHECK(slurp((out / "model.pnml.report" / "notes.txt").string()) == "keep too");
    CHECK(fs::exists(out / "model.pnml.report" / "report.json"));
    // synth refuses a directory that is not empty (it never writes into or clears one) ...
    r = run_tool({"synth", "--out", out.string(), "--subjects", "2", "--quiet"}, t / "s.log");
    CHECK(r.exit.code != 0);
    CHECK(contains(r.out, "not an empty directory"));
    CHECK(slurp((out / "unrelated.txt").string()) == "keep");
    CHECK(fs::exists(out / "body.pnb"));
}

// ---- Partly unreadable corpora -----------------------------------------------------------

TEST_CASE("learn: a partly unreadable corpus stops with the list of bad scans and --skip-bad learns from the rest") {
    TempDir t;
    const std::string c = t / "corpus";
    write_corpus(c);
    const nlohmann::json manifest = nlohmann::json::parse(slurp(c + "/manifest.json"));
    std::vector<std::string> files;
    for (const auto& s : manifest["scans"]) files.push_back(c + "/" + s["file"].get<std::string>());
    REQUIRE(files.size() == 60);
    // 3: truncated; 17: a tetrahedron (wrong vertex count); 30: missing; 44: a NaN coordinate.
    {
        const std::string b = slurp(files[3]);
        put(files[3], b.substr(0, b.size() / 2));
    }
    put(files[17], "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
                   "0 0 0\n1 0 0\n0 1 0\n0 0 1\n");
    fs::remove(files[30]);
    {
        PlyMesh m;
        REQUIRE(read_ply(files[44], m));
        std::string b = slurp(files[44]);
        // The scans are binary little-endian PLY: vertex 7's y becomes a quiet NaN.
        const size_t body = b.find("end_header\n") + 11;
        const float nan = std::nanf("");
        std::memcpy(&b[body + (7 * 3 + 1) * 4], &nan, 4);
        put(files[44], b);
    }
    const std::string model = t / "model.pnml";
    Run r = run_tool({"learn", c, "--out", model, "--quiet"}, t / "stop.log");
    INFO(r.out);
    CHECK(r.exit.code == 1);
    CHECK(contains(r.out, "4 of 60 scans cannot be used"));
    CHECK(contains(r.out, files[3] + ": "));
    CHECK(contains(r.out, files[17] + ": 4 vertices, the template has 642"));
    CHECK(contains(r.out, files[30] + ": cannot open: No such file or directory"));
    CHECK(contains(r.out, files[44] + ": vertex 7 has a non-finite coordinate"));
    CHECK(contains(r.out, "stopped before learning"));
    CHECK(contains(r.out, "--skip-bad"));
    CHECK(!fs::exists(model));  // nothing learned, nothing written but the list
    const nlohmann::json list = nlohmann::json::parse(slurp(model + ".report/bad_scans.json"));
    REQUIRE(list["bad_scans"].size() == 4);
    const size_t bad_index[] = {3, 17, 30, 44};
    for (size_t k = 0; k < 4; ++k) {
        CHECK(list["bad_scans"][k]["index"] == bad_index[k]);
        CHECK(list["bad_scans"][k]["file"] == files[bad_index[k]]);
        CHECK(!list["bad_scans"][k]["reason"].get<std::string>().empty());
    }
    // Every line of the report has file and reason; the good scans are not in it.
    for (size_t i = 0; i < files.size(); ++i)
        if (i != 3 && i != 17 && i != 30 && i != 44) CHECK_MESSAGE(!contains(r.out, files[i] + ":"), files[i]);

    r = run_tool({"learn", c, "--out", model, "--skip-bad", "--components", "6"}, t / "skip.log");
    CHECK(r.exit.code == 0);
    CHECK(contains(r.out, "4 of 60 scans cannot be used"));
    CHECK(contains(r.out, files[30] + ": cannot open"));
    CHECK(contains(r.out, "learning from the other 56 scans"));
    REQUIRE(fs::exists(model));
    const nlohmann::json rep = nlohmann::json::parse(slurp(model + ".report/report.json"));
    CHECK(rep["corpus"]["scans"] == 56);
    REQUIRE(rep["skipped_scans"].size() == 4);
    CHECK(rep["skipped_scans"][2]["file"] == files[30]);
    CHECK(contains(rep["skipped_scans"][1]["reason"].get<std::string>(), "4 vertices"));
    CHECK(contains(slurp(model + ".report/summary.txt"), "SKIPPED 4 unusable scans"));
    CHECK(contains(slurp(model + ".report/summary.txt"), files[44]));
    // The same model as learning from a corpus without those scans.
    const std::string model_b = t / "model_b.pnml";
    {
        nlohmann::json m = manifest;
        nlohmann::json kept = nlohmann::json::array();
        for (size_t i = 0; i < files.size(); ++i)
            if (i != 3 && i != 17 && i != 30 && i != 44) kept.push_back(manifest["scans"][i]);
        m["scans"] = kept;
        put(c + "/manifest_good.json", m.dump());
    }
    r = run_tool({"learn", c + "/manifest_good.json", "--out", model_b, "--components", "6", "--quiet"}, t / "good.log");
    CHECK_MESSAGE(r.exit.code == 0, r.out);
    CHECK(slurp(model) == slurp(model_b));
    CHECK(!fs::exists(model_b + ".report/bad_scans.json"));
}

// ---- Huge and absurd inputs (issue 9 part 4) -------------------------------------------

TEST_CASE("learn: a manifest of 100000 scans (all missing) gives the report in bounded memory") {
    TempDir t;
    const std::string c = t / "corpus";
    write_corpus(c, 2, 3);
    nlohmann::json m = nlohmann::json::parse(slurp(c + "/manifest.json"));
    nlohmann::json scans = nlohmann::json::array();
    for (int i = 0; i < 100000; ++i)
        scans.push_back({{"file", "missing/scan_" + std::to_string(i) + ".ply"}, {"subject", "s" + std::to_string(i / 10)}, {"sex", "female"}, {"trial", "normal"}});
    m["scans"] = scans;
    put(c + "/manifest.json", m.dump());
    const std::string model = t / "model.pnml";
    const Run r = run_tool({"learn", c, "--out", model, "--skip-bad", "--quiet"}, t / "huge.log");
    INFO(r.out.substr(0, 4000));
    CHECK(r.exit.code == 1);
    CHECK(contains(r.out, "100000 of 100000 scans cannot be used"));
    CHECK(contains(r.out, "missing/scan_0.ply: cannot open"));
    CHECK(contains(r.out, "... and 99900 more"));
    CHECK(contains(r.out, "at least 2 scans"));  // --skip-bad leaves nothing to learn from
    const nlohmann::json list = nlohmann::json::parse(slurp(model + ".report/bad_scans.json"));
    CHECK(list["bad_scans"].size() == 100000);
    CHECK(list["bad_scans"][99999]["file"] == c + "/missing/scan_99999.ply");
    CHECK(!fs::exists(model));
    MESSAGE("100,000 missing scans: peak RSS " << r.exit.max_rss_kib / 1024 << " MiB, " << r.seconds << " s");
    // The manifest is 9 MB; the reader keeps compact entries (no JSON tree, no meshes): the
    // whole run stays far below what a mesh per scan (642 x 12 bytes x 100,000 = 770 MB) would take.
    CHECK(r.exit.max_rss_kib > 0);
    if (kCheckRss) CHECK(r.exit.max_rss_kib < 128 * 1024);
}

TEST_CASE("corpus manifest: more than 1000000 scans or 2^25 labels are refused while reading") {
    TempDir t;
    const std::string c = t / "corpus";
    write_corpus(c, 2, 3);
    std::string manifest = slurp(c + "/manifest.json");
    const size_t at = manifest.find("\"scans\"");
    REQUIRE(at != std::string::npos);
    std::string scans = "\"scans\":[";
    scans.reserve(1000001 * 36);
    for (int i = 0; i <= 1000000; ++i) scans += (i ? ",{\"file\":\"a\",\"subject\":\"b\",\"sex\":\"m\"}" : "{\"file\":\"a\",\"subject\":\"b\",\"sex\":\"m\"}");
    scans += "],\"x\"";
    put(c + "/manifest.json", manifest.substr(0, at) + scans + manifest.substr(at + 7));  // the old scans become "x"
    std::unique_ptr<ScanSource> src;
    Status s = open_corpus(c, src);
    REQUIRE_FALSE(s);
    CHECK(contains(s.message(), "manifest.json: more than 1000000 scans"));
    // Part labels beyond 2^25 (twice PN_MODEL_MAX_TRIANGLES' worth of text is not needed: the
    // count is checked as they arrive).
    std::string labels = "{\"parts\":{\"triangle_labels\":[";
    labels.reserve((size_t(1) << 25) * 2 + 64);
    for (size_t i = 0; i <= (size_t(1) << 25); ++i) labels += i ? ",0" : "0";
    labels += "]}}";
    put(c + "/manifest.json", labels);
    s = open_corpus(c, src);
    REQUIRE_FALSE(s);
    CHECK(contains(s.message(), "parts.triangle_labels: more than 2^25 entries"));
    // Known fields of the wrong type or given twice, and broken JSON, name what is wrong.
    put(c + "/manifest.json", "{\"template\":\"t.ply\",\"template\":\"u.ply\"}");
    CHECK(contains(open_corpus(c, src).message(), "field 'template' given twice"));
    put(c + "/manifest.json", "{\"regions\":{\"a\":1}}");
    CHECK(contains(open_corpus(c, src).message(), "field 'regions'"));
    put(c + "/manifest.json", "{\"scans\":[{\"file\":\"a\",\"subject\":\"b\",\"sex\":3}]}");
    CHECK(contains(open_corpus(c, src).message(), "scans[0]: field 'sex' must be"));
    put(c + "/manifest.json", "[1,2]");
    CHECK(contains(open_corpus(c, src).message(), "not a JSON object"));
    put(c + "/manifest.json", "{\"template\":\"t.ply\",");
    CHECK(contains(open_corpus(c, src).message(), "not valid JSON at byte"));
}

TEST_CASE("clip import: a 5 GB CSV and an endless stream are refused naming the 1 GiB limit without reading them") {
    TempDir t;
    const std::string big = t / "huge.csv";
    {
        // Sparse: 5 GB long, a few bytes on disk.
        const int fd = ::open(big.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        REQUIRE(fd >= 0);
        const char head[] = "time_s,flow\n0,0\n";
        REQUIRE(::write(fd, head, sizeof head - 1) == ssize_t(sizeof head - 1));
        REQUIRE(::ftruncate(fd, off_t(5) * 1000 * 1000 * 1000) == 0);
        ::close(fd);
    }
    Run r = run_tool({"clip", big, "--out", t / "huge.pnc"}, t / "csv.log");
    INFO(r.out);
    CHECK(r.exit.code == 1);
    CHECK(contains(r.out, "huge.csv: file is 5000000000 bytes, above the limit of 1073741824"));
    MESSAGE("5 GB CSV refused in " << r.seconds << " s, peak RSS " << r.exit.max_rss_kib / 1024 << " MiB");
    CHECK(r.seconds < 5);
    if (kCheckRss) CHECK(r.exit.max_rss_kib < 64 * 1024);  // (a few samples at most: it is refused at once)
    CHECK(!fs::exists(t / "huge.pnc"));
    // A stream (here a FIFO that a writer keeps filling) is refused: the importer needs the size.
    const std::string fifo = t / "stream.csv";
    REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
    // The writer waits (at most 10 s) for a reader, then writes until the reader goes away.
    const auto old_pipe = std::signal(SIGPIPE, SIG_IGN);
    std::thread writer([&] {
        int fd = -1;
        for (int i = 0; i < 10000 && fd < 0; ++i) {
            fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);  // ENXIO while nobody reads
            if (fd < 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
        if (fd < 0) return;
        std::string chunk = "time_s,flow\n";
        for (int i = 0; i < 4096; ++i) chunk += "0.01,0.5\n";
        for (int i = 0; i < 100000; ++i) {
            const ssize_t n = ::write(fd, chunk.data(), chunk.size());
            if (n < 0 && errno == EAGAIN) {
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
                continue;
            }
            if (n <= 0) break;  // EPIPE: the reader closed it
        }
        ::close(fd);
    });
    r = run_tool({"clip", fifo, "--out", t / "stream.pnc"}, t / "fifo.log");
    // The importer opened the FIFO (the writer got its reader) and closed it: the writer stops.
    writer.join();
    std::signal(SIGPIPE, old_pipe);
    CHECK(r.exit.code == 1);
    CHECK(contains(r.out, "stream.csv: not a regular file"));
    CHECK(!fs::exists(t / "stream.pnc"));
}

TEST_CASE("glTF: an accessor claiming 2^31 vertices is refused before anything is allocated") {
    TempDir t;
    // A triangle with a 36-byte buffer whose POSITION accessor claims 2^31 vertices.
    const std::string gltf =
        std::string(R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"scene":0,"nodes":[{"mesh":0}],)") +
        R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)" +
        R"("accessors":[{"bufferView":0,"componentType":5126,"count":2147483648,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],)" +
        R"("bufferViews":[{"buffer":0,"byteLength":36}],)" +
        R"("buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]})";
    const std::string path = t / "huge.gltf";
    put(path, gltf);
    Character ch;
    Status s = import_character(path, {}, ch);
    REQUIRE_FALSE(s);
    MESSAGE("character import: " << s.message());
    CHECK(contains(s.message(), "huge.gltf"));
    CHECK(contains(s.message(), "2147483648"));
    TriMesh m;
    s = read_gltf_mesh(path, m);
    REQUIRE_FALSE(s);
    MESSAGE("template import: " << s.message());
    CHECK(contains(s.message(), "huge.gltf"));
    const Run r = run_tool({"bake", "--model", "synthetic", "--character", path, "--out", t / "o.pnb"}, t / "gltf.log");
    CHECK(r.exit.code == 1);
    CHECK(contains(r.out, "huge.gltf"));
    MESSAGE("bake --character huge.gltf refused in " << r.seconds << " s, peak RSS " << r.exit.max_rss_kib / 1024 << " MiB");
    if (kCheckRss) CHECK(r.exit.max_rss_kib < 64 * 1024);  // (a few samples at most: it is refused at once)
    CHECK(!fs::exists(t / "o.pnb"));
}

TEST_CASE("PLY: headers lying about their counts are refused with the file and the element named") {
    TempDir t;
    const std::string props = "property float x\nproperty float y\nproperty float z\n";
    const std::string faces = "element face 4\nproperty list uchar int vertex_indices\n";
    const std::string body = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    PlyMesh m;
    auto refused = [&](const std::string& name, const std::string& text) {
        put(t / name, text);
        const Status s = read_ply(t / name, m);
        CHECK_MESSAGE(!s, name);
        if (!s) {
            CHECK_MESSAGE(contains(s.message(), name), s.message());
            MESSAGE(name << ": " << s.message());
        }
        return s.message();
    };
    auto says = [&](const std::string& message, const std::string& what) { CHECK_MESSAGE(contains(message, what), message); };
    // More vertices than the body holds (ASCII: the face lines are read as vertices, then faces run out).
    refused("more.ply", "ply\nformat ascii 1.0\nelement vertex 6\n" + props + faces + "end_header\n" + body);
    // More faces than the body holds.
    says(refused("faces.ply", "ply\nformat ascii 1.0\nelement vertex 4\n" + props + "element face 9\nproperty list uchar int vertex_indices\nend_header\n" + body),
         "truncated in element 'face'");
    // Binary: a count the file size allows for the vertices but not for the faces after them.
    {
        std::string b = "ply\nformat binary_little_endian 1.0\nelement vertex 4\n" + props + "element face 1000\nproperty list uchar int vertex_indices\nend_header\n";
        const float v[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
        b.append((const char*)v, sizeof v);
        b += std::string(13 * 10, '\0');  // 10 faces' worth of bytes for 1000 claimed
        says(refused("binary.ply", b), "element 'face' claims 1000 items, more than the 130 bytes left can hold");
    }
    // 2^28 + 1 items (over the per-element limit) and a negative count.
    says(refused("limit.ply", "ply\nformat ascii 1.0\nelement vertex 268435457\n" + props + faces + "end_header\n" + body),
         "limit.ply:3: element 'vertex' claims 268435457 items, above the limit of 2^28");
    says(refused("negative.ply", "ply\nformat ascii 1.0\nelement vertex -4\n" + props + faces + "end_header\n" + body),
         "negative.ply:3: bad element line");
    // A list count above 64 entries.
    refused("list.ply", "ply\nformat ascii 1.0\nelement vertex 4\n" + props + "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                        "0 0 0\n1 0 0\n0 1 0\n0 0 1\n200 0 1 2\n");
    // Fewer vertices than indices reach: an index out of range.
    refused("index.ply", "ply\nformat ascii 1.0\nelement vertex 3\n" + props + faces + "end_header\n" + "0 0 0\n1 0 0\n0 1 0\n" +
                             "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
}
