// libFuzzer harness: the learned-model (.pnml) reader, and the model evaluation on whatever it accepts.
#include <cstdint>
#include <cstring>
#include <vector>

#include "pneuma/baker/model_file.hpp"
#include "pneuma/pneuma.h"

#include "container_input.hpp"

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
    return fuzz_container_input(data, size, [](void* bytes, size_t n) { exercise((const uint8_t*)bytes, n); });
}
