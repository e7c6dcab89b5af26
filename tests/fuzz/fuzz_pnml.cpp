// libFuzzer harness: the learned-model (.pnml) reader, and the model evaluation on whatever it accepts.
#include <cstdint>
#include <cstring>
#include <vector>

#include "pneuma/baker/model_file.hpp"
#include "pneuma/pneuma.h"

namespace {

void exercise(const uint8_t* bytes, size_t size) {
    pneuma::baker::LearnedModel m;
    if (pneuma::baker::read_model({bytes, size}, "fuzz", m).ok() && m.mesh.vertex_count() <= (1u << 16)) {
        std::vector<double> w(m.basis_count), pose(m.part_count() * 3);
        pneuma::baker::model_weights(m, 0.5, 1.0, w.data());
        pneuma::baker::model_pose_change(m, 0.5, 1.0, pose.data());
        (void)pneuma::baker::describe_model_json(m);
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    // The container reader requires 16-byte alignment; the fuzzer's buffer has none.
    std::vector<uint64_t> storage((size + 15) / 8 + 2);
    uint8_t* bytes = (uint8_t*)(((uintptr_t)storage.data() + 15) & ~uintptr_t(15));
    if (size) std::memcpy(bytes, data, size);
    exercise(bytes, size);
    // Again with the checksum made right, so mutations reach the structural validation too.
    if (size >= PN_HEADER_SIZE) {
        pn_file_header h;
        std::memcpy(&h, bytes, sizeof(h));
        if (h.total_size >= PN_HEADER_SIZE && h.total_size <= size) {
            h.checksum = pn_crc32(0, bytes + PN_HEADER_SIZE, (size_t)(h.total_size - PN_HEADER_SIZE));
            std::memcpy(bytes, &h, sizeof(h));
            exercise(bytes, size);
        }
    }
    return 0;
}
