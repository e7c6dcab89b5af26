// libFuzzer harness: the corpus manifest reader (open_corpus). The input is written as
// manifest.json in a private temporary directory that also holds a valid one-tetrahedron
// template.ply and a scan.ply, so mutations get past the template into the part, region,
// anchor and scan fields; every scan the manifest lists is then read.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "pneuma/baker/corpus.hpp"
#include "pneuma/baker/learn.hpp"

#include "temp_file.hpp"

namespace {

const char kTetra[] =
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
    "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const bool ready = [] {
        fuzz_write_file("template.ply", (const uint8_t*)kTetra, std::strlen(kTetra));
        fuzz_write_file("scan.ply", (const uint8_t*)kTetra, std::strlen(kTetra));
        return true;
    }();
    (void)ready;
    fuzz_write_file("manifest.json", data, size);
    std::unique_ptr<pneuma::baker::ScanSource> src;
    if (pneuma::baker::open_corpus(fuzz_temp_dir(), src)) {
        const size_t n = src->scan_count();
        for (size_t i = 0; i < n && i < 16; ++i) {
            pneuma::baker::Scan s;
            if (src->read(i, s) && s.vertices.size() != src->mesh().vertices.size()) std::abort();
        }
    }
    return 0;
}
