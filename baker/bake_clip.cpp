// Breath clips for `bake --clip`: a .pnc asset (the clips pipeline's output) or a "time_s,s,v"
// CSV, as the samples of the glTF weights animation.
#include <cmath>
#include <cstring>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/clip.h"
#include "pneuma/format.h"

namespace pneuma::baker {

Status load_breath_samples(const std::string& path, float rate_hz, std::vector<BreathSample>& out) {
    out.clear();
    if (!(rate_hz > 0.f && rate_hz <= 1000.f)) return Status::error(path + ": sample rate must be in (0, 1000] Hz");
    AlignedBytes bytes;
    if (Status s = read_file(path, bytes, uint64_t(256) << 20); !s) return s;
    uint32_t magic = 0;
    if (bytes.size() >= 4) std::memcpy(&magic, bytes.data(), 4);
    if (magic != PN_MAGIC_CLIP) return load_breath_csv(path, out);
    pn_clip clip;
    if (pn_result r = pn_clip_load(bytes.data(), bytes.size(), &clip); r != PN_OK)
        return Status::error(path + ": invalid breath clip (.pnc): " + pn_result_message(r));
    const float duration = pn_clip_duration(&clip);
    const size_t frames = (size_t)std::floor(duration * rate_hz) + 1;
    if (frames > (size_t(1) << 22)) return Status::error(path + ": clip too long for a glTF animation at this rate");
    pn_clip_cursor cursor;
    pn_clip_cursor_reset(&cursor);
    out.reserve(frames);
    for (size_t i = 0; i < frames; ++i) {
        BreathSample b;
        b.time_s = std::fmin((float)i / rate_hz, duration);
        float v = 0.f, s = 0.5f;
        pn_clip_sample(&clip, b.time_s, 0, &cursor, &v, &s);
        b.v = v - clip.info->rest_level_l;  // rest-relative, as the weight table expects
        b.s = s;
        out.push_back(b);
    }
    return {};
}

}  // namespace pneuma::baker
