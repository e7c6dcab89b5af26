// Regression tests for what the fuzzers (tests/fuzz, docs/reliability.md) found in the readers,
// and the resource limits those readers state: each hostile input is refused quickly with a
// message naming the file and the field, without allocating for what the header claims.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "pneuma/baker/character.hpp"
#include "pneuma/baker/clip.hpp"
#include "pneuma/baker/corpus.hpp"
#include "pneuma/baker/mesh_import.hpp"
#include "pneuma/baker/mesh_io.hpp"
#include "temp_dir.hpp"

using namespace pneuma::baker;
namespace fs = std::filesystem;
using pneuma_test::TempDir;

namespace {

const char kTetraBody[] = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
const char kHeaderTail[] =
    "property float x\nproperty float y\nproperty float z\n"
    "element face 4\nproperty list uchar int vertex_indices\nend_header\n";

}  // namespace

TEST_CASE("PLY: a header lying about its vertex count is refused before anything is reserved") {
    TempDir d;
    PlyMesh m;
    for (const char* format : {"ascii", "binary_little_endian"}) {
        const std::string p = d.write("lie.ply", std::string("ply\nformat ") + format + " 1.0\nelement vertex 268435456\n" + kHeaderTail + kTetraBody);
        const Status s = read_ply(p, m);
        REQUIRE_FALSE(s);
        CHECK(s.message().find("lie.ply") != std::string::npos);
        CHECK(s.message().find("element 'vertex' claims 268435456 items") != std::string::npos);
    }
    // The honest file reads.
    REQUIRE(read_ply(d.write("ok.ply", std::string("ply\nformat ascii 1.0\nelement vertex 4\n") + kHeaderTail + kTetraBody), m));
    CHECK(m.vertices.size() == 12);
    CHECK(m.triangles.size() == 12);
}

TEST_CASE("PLY: elements without properties cannot make the reader spin") {
    // Before the fix: 2^28 empty iterations per such element, a hang with many of them.
    TempDir d;
    std::string h = "ply\nformat binary_little_endian 1.0\n";
    for (int i = 0; i < 1000; ++i) h += "element junk" + std::to_string(i) + " 268435456\n";
    PlyMesh m;
    const Status s = read_ply(d.write("empty.ply", h + "end_header\n"), m);
    REQUIRE_FALSE(s);
    CHECK(s.message().find("element 'junk0' has 268435456 items but no properties") != std::string::npos);
}

TEST_CASE("OBJ template reader: limits on vertices, triangles and file size name the line") {
    TempDir d;
    const std::string p = d.write("t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nf 1 2 3 4 5\n");
    TriMesh m;
    TemplateImportOptions o;
    REQUIRE(read_obj_mesh(p, o, m));
    CHECK(m.triangles.size() == 3);
    o.max_vertices = 4;
    Status s = read_obj_mesh(p, o, m);
    REQUIRE_FALSE(s);
    CHECK(s.message().find("t.obj:5: more than 4 vertices") != std::string::npos);
    o = {};
    o.max_triangles = 2;
    s = read_obj_mesh(p, o, m);
    REQUIRE_FALSE(s);
    CHECK(s.message().find("t.obj:6: more than 2 triangles") != std::string::npos);
    o = {};
    o.max_file_bytes = 16;
    s = read_obj_mesh(p, o, m);
    REQUIRE_FALSE(s);
    CHECK(s.message().find("above the limit of 16") != std::string::npos);
    s = read_obj_mesh(d.write("nan.obj", "v 0 0 nan\n"), {}, m);
    CHECK_FALSE(s);
}

TEST_CASE("OBJ template reader: a long group name is stored once, not once per face") {
    // Before the fix every face copied its group name: a 256 KiB name and 64 Ki faces (a 0.8 MB
    // file) asked for 16 GiB. Now faces hold an index; the group selection still works.
    TempDir d;
    std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\ng " + std::string(256 * 1024, 'x') + "\n";
    for (int i = 0; i < 65536; ++i) obj += "f 1 2 3\n";
    obj += "g body\nf 1 3 2\nf 1 2 4\ng other\nf 2 3 4\n";
    TriMesh m;
    REQUIRE(read_obj_mesh(d.write("g.obj", obj), {}, m));
    CHECK(m.triangles.size() == 2);  // only group "body"
    CHECK(m.positions.size() == 4);
}

TEST_CASE("corpus manifest: an anchor index above 2^32 is refused, not truncated") {
    TempDir d;
    d.write("template.ply", std::string("ply\nformat ascii 1.0\nelement vertex 4\n") + kHeaderTail + kTetraBody);
    d.write("manifest.json",
            R"({"template":"template.ply","parts":{"names":["torso"],"triangle_labels":[0,0,0,0]},)"
            R"("regions":[1,2,0,0],"anchor":[4294967296],"scans":[]})");
    std::unique_ptr<ScanSource> src;
    const Status s = open_corpus(d.path.string(), src);
    REQUIRE_FALSE(s);
    CHECK(s.message().find("'anchor' must hold vertex indices") != std::string::npos);
}

TEST_CASE("glTF template reader: a byteStride that wraps offset + count * stride is refused") {
    // Found when the template reader parsed glTF itself: 4 * 2^62 wrapped to 0, the bounds check
    // passed and the reader walked 2^62 bytes past the buffer. It now reads through the
    // character importer (tinygltf); the inputs stay as regression tests.
    TempDir d;
    const std::string buffer = std::string(R"({"byteLength":60,"uri":"data:application/octet-stream;base64,)") + std::string(80, 'A') + "\"}";
    auto gltf = [&](const std::string& stride, const std::string& extra_buffers) {
        return std::string(R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)") +
               R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)" +
               R"("accessors":[{"bufferView":0,"componentType":5126,"count":5,"type":"VEC3"}],)" +
               R"("bufferViews":[{"buffer":0,"byteLength":60)" + stride + "}],\"buffers\":[" + buffer + extra_buffers + "]}";
    };
    TriMesh m;
    Status s = read_gltf_mesh(d.write("wrap.gltf", gltf(",\"byteStride\":4611686018427387904", "")), m);
    REQUIRE_FALSE(s);
    CHECK(s.message().find("wrap.gltf: ") != std::string::npos);
    CHECK(s.message().find("byteStride") != std::string::npos);
    // A second buffer without a uri outside a GLB (before: a copy of the BIN chunk per buffer).
    s = read_gltf_mesh(d.write("nouri.gltf", gltf("", ",{\"byteLength\":0}")), m);
    REQUIRE_FALSE(s);
    CHECK(s.message().find("nouri.gltf: ") != std::string::npos);
    CHECK(s.message().find("'uri' is missing") != std::string::npos);
}

TEST_CASE("clip import: a header that is not UTF-8 still makes a clip (found by fuzz_clip_csv)") {
    // Before the fix the column names went into the clip's metadata JSON as they were, and
    // nlohmann::json::dump threw type_error 316 (invalid UTF-8): std::terminate in pneuma-bake.
    // Now invalid bytes become U+FFFD in the metadata.
    std::string csv = "ti\xff\xffme_ms;volume_\xb5l\n";
    for (int i = 0; i < 400; ++i) csv += std::to_string(i * 40) + ";" + std::to_string(250.0 + 250.0 * std::sin(i * 40 * 6.283185307 / 4000.0)) + "\n";
    ImportedRecording rec;
    ClipImportOptions o;
    o.time_column = "1";
    o.signal_column = "2";
    o.kind = SignalKind::volume;
    o.unit = SignalUnit::millilitres;
    o.time_scale = 0.001f;
    const Status si = import_recording(csv, "latin1.csv", o, rec);
    REQUIRE_MESSAGE(si, si.message());
    RawClip clip;
    const Status sb = build_clip(rec, "latin1.csv", ClipFitOptions{}, clip);
    REQUIRE_MESSAGE(sb, sb.message());
    CHECK(clip.metadata_json.find("\xef\xbf\xbd") != std::string::npos);  // U+FFFD
    std::vector<uint8_t> bytes;
    CHECK(write_clip(clip, bytes));
}

TEST_CASE("PLY: an empty element without properties is accepted (found by fuzz_ply)") {
    // The first version of the count check above divided by the minimum item size, 0 here.
    TempDir d;
    PlyMesh m;
    const Status s = read_ply(d.write("e.ply", std::string("ply\nformat ascii 1.0\nelement vertex 4\n") +
                                                   "property float x\nproperty float y\nproperty float z\nelement junk 0\n" +
                                                   "element face 4\nproperty list uchar int vertex_indices\nend_header\n" + kTetraBody),
                              m);
    REQUIRE_MESSAGE(s, s.message());
    CHECK(m.triangles.size() == 12);
}

TEST_CASE("PLY: a huge, fractional or NaN list count or index is refused, never cast (found by fuzz_ply in CI)") {
    // The fuzzer's input: an ASCII face whose count is 4.4e84; the error message cast it to long.
    TempDir d;
    PlyMesh m;
    const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                             "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
    for (const char* face : {"44444444444444444444444444444444444444444444444444444444444444444444444444444444444440 0 1 2\n",
                             "2.5 0 1 2\n", "nan 0 1 2\n", "-1 0 1 2\n", "3 0 1 1e40\n", "3 0 1 nan\n", "3 0 1 1.5\n"}) {
        const Status s = read_ply(d.write("bad.ply", head + face), m);
        CHECK_FALSE(s);
        CHECK_MESSAGE(s.message().find("bad.ply") != std::string::npos, s.message());
    }
    REQUIRE(read_ply(d.write("ok.ply", head + "3 0 1 2\n"), m));
    CHECK(m.triangles.size() == 3);
}

TEST_CASE("glTF: signed index types and short TRS arrays are refused, never cast or overread (found by fuzz_gltf in CI)") {
    // fuzz_gltf found two bugs of the template reader when it parsed glTF itself: indices of a
    // signed type (SHORT, -2047) cast to unsigned (UBSan), and a node "translation" with fewer
    // than 3 numbers read past the JSON array (ASan, heap-buffer-overflow in nlohmann::json).
    // The character importer had the first one too. Both readers are now one (tinygltf).
    TempDir d;
    // Four vertices (a tetrahedron), 12 indices; `extra` goes into the node.
    const std::string positions = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/";  // 48 bytes
    auto gltf = [&](int index_type, const std::string& node_extra) {
        // Index bytes: 0 2 1, 0 1 3, 0 3 2, 1 2 3 as 16-bit, then 0xF801 (-2047 signed) in the last one.
        const std::string idx = index_type == 5122 ? "AAACAAEAAAABAAMAAAADAAIAAQACAAH4" : "AAACAAEAAAABAAMAAAADAAIAAQACAAMA";
        return std::string(R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0)") + node_extra + "}]," +
               R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)" +
               R"("accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3"},)" +
               R"({"bufferView":1,"componentType":)" + std::to_string(index_type) + R"(,"count":12,"type":"SCALAR"}],)" +
               R"("bufferViews":[{"buffer":0,"byteLength":48},{"buffer":1,"byteLength":24}],)" +
               R"("buffers":[{"byteLength":48,"uri":"data:application/octet-stream;base64,)" + positions + R"("},)" +
               R"({"byteLength":24,"uri":"data:application/octet-stream;base64,)" + idx + R"("}]})";
    };
    TriMesh m;
    Character c;
    REQUIRE_MESSAGE(read_gltf_mesh(d.write("ok.gltf", gltf(5123, "")), m), "the well-formed file reads");
    CHECK(m.triangles.size() == 4);
    const std::string signed_path = d.write("signed.gltf", gltf(5122, ""));
    for (const Status& s : {read_gltf_mesh(signed_path, m), import_character(signed_path, {}, c)}) {
        CHECK_FALSE(s);
        CHECK_MESSAGE(s.message().find("signed.gltf") != std::string::npos, s.message());
        CHECK_MESSAGE(s.message().find("componentType: 5122 is not an unsigned integer type") != std::string::npos, s.message());
    }
    for (const char* trs : {R"(,"translation":[0,0])", R"(,"rotation":[0,0,1])", R"(,"scale":[1,1])"}) {
        const std::string path = d.write("short.gltf", gltf(5123, trs));
        for (const Status& s : {read_gltf_mesh(path, m), import_character(path, {}, c)}) {
            CHECK_FALSE(s);
            CHECK_MESSAGE(s.message().find("short.gltf: nodes[0].") != std::string::npos, s.message());
            CHECK_MESSAGE(s.message().find("numbers, has") != std::string::npos, s.message());
        }
    }
}
