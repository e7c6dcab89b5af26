// vulkan_crowd: a crowd of NPCs sharing one baked character breathes on the GPU.
//
//   vulkan_crowd ASSET.pnb [NPCS] [FRAMES]
//
// Every frame the CPU computes each NPC's weights from its breath state (s, v) with
// pn_weights and writes them into the batch's mapped weight buffer; one pn_vk_cmd_evaluate
// records the evaluation of the whole crowd. After the last frame one frame is read back and
// checked against the CPU path. In an engine, replace the standalone helper with your own
// VkInstance/VkDevice/queue family and record into your frame's command buffer.
#include <pneuma/pneuma.h>
#include <pneuma/vulkan.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <vector>

namespace {

struct Free {
    void operator()(void* p) const { std::free(p); }
};

// The runtime reads assets in place from 16-byte aligned bytes.
std::unique_ptr<uint8_t, Free> read_aligned(const char* path, size_t& size) {
    std::ifstream f(path, std::ios::binary | std::ios::ate);
    if (!f) return nullptr;
    size = (size_t)f.tellg();
    std::unique_ptr<uint8_t, Free> bytes((uint8_t*)std::aligned_alloc(16, (size + 15) / 16 * 16));
    f.seekg(0);
    if (!bytes || !f.read((char*)bytes.get(), (std::streamsize)size)) return nullptr;
    return bytes;
}

// One NPC's breathing at time t: its own type s, rate and depth (a raised cosine per breath).
void breath(uint32_t npc, float t, float* s, float* v) {
    const float period = 3.5f + 1.5f * std::fmod(npc * 0.618f, 1.f);  // 3.5 to 5 s per breath
    const float depth = 0.4f + 0.5f * std::fmod(npc * 0.377f, 1.f);   // tidal volume, litres
    *s = std::fmod(npc * 0.2137f, 1.f);                                 // chest share
    *v = depth * 0.5f * (1.f - std::cos(6.2831853f * (t / period + npc * 0.1f)));
}

int fail(const char* what, pn_vk_result r) {
    std::fprintf(stderr, "vulkan_crowd: %s: %s\n", what, pn_vk_result_message(r));
    return 1;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: vulkan_crowd ASSET.pnb [NPCS] [FRAMES]\n");
        return 2;
    }
    const uint32_t npcs = argc > 2 ? (uint32_t)std::atoi(argv[2]) : 256;
    const uint32_t frames = argc > 3 ? (uint32_t)std::atoi(argv[3]) : 60;
    size_t size = 0;
    auto bytes = read_aligned(argv[1], size);
    pn_baked baked;
    pn_result lr = bytes ? pn_baked_load(bytes.get(), size, &baked) : PN_ERROR_NULL_ARGUMENT;
    if (lr != PN_OK) {
        std::fprintf(stderr, "vulkan_crowd: cannot load %s: %s\n", argv[1], pn_result_message(lr));
        return 1;
    }
    const uint32_t N = pn_baked_vertex_count(&baked), M = pn_baked_basis_count(&baked);
    if (npcs == 0 || frames == 0) return 2;

    // Tools and samples only: a device of our own. An engine passes its own to pn_vk_context_create.
    pn_vk_standalone* sa = nullptr;
    pn_vk_result r = pn_vk_standalone_create(nullptr, &sa);
    if (r == PN_VK_ERROR_NO_VULKAN || r == PN_VK_ERROR_NO_DEVICE) {
        std::printf("vulkan_crowd: skipped, no Vulkan implementation (%s)\n", pn_vk_result_message(r));
        return 77;
    }
    if (r != PN_VK_OK) return fail("device", r);
    pn_vk_context_desc cd;
    pn_vk_standalone_context_desc(sa, &cd);
    pn_vk_context* ctx = nullptr;
    if ((r = pn_vk_context_create(&cd, &ctx)) != PN_VK_OK) return fail("context", r);

    // Static data: the model's bases go up once.
    pn_vk_model* model = nullptr;
    if ((r = pn_vk_model_create(ctx, &baked, &model)) != PN_VK_OK) return fail("model", r);

    // The crowd's output: dense deltas, one block of N float3 per NPC (an engine would bind it
    // as a vertex stream and add it to the rest positions in its vertex shader, or pass its
    // rest positions in pn_vk_batch_desc.rest). READBACK memory so this sample can read it.
    const VkDeviceSize out_bytes = pn_vk_batch_output_bytes(model, PN_VK_OUTPUT_DENSE, npcs, 12, (VkDeviceSize)N * 12);
    pn_vk_buffer out{};
    if ((r = pn_vk_buffer_create(ctx, out_bytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, PN_VK_MEMORY_READBACK, &out)) != PN_VK_OK)
        return fail("output buffer", r);
    pn_vk_batch_desc bd{};
    bd.model = model;
    bd.max_npcs = npcs;
    bd.output = PN_VK_OUTPUT_DENSE;
    bd.out = {out.buffer, 0, out.size};
    bd.out_stride = 12;
    bd.out_npc_stride = (VkDeviceSize)N * 12;
    pn_vk_batch* batch = nullptr;  // weights: a mapped buffer owned by the batch
    if ((r = pn_vk_batch_create(ctx, &bd, &batch)) != PN_VK_OK) return fail("batch", r);
    float* weights = pn_vk_batch_weights(batch);

    uint64_t gpu_ns_total = 0;
    for (uint32_t f = 0; f < frames; ++f) {
        const float t = f / 60.f;
        for (uint32_t n = 0; n < npcs; ++n) {  // per frame only the weights change
            float s, v;
            breath(n, t, &s, &v);
            pn_weights(&baked, s, v, weights + (size_t)n * M, M);
        }
        VkCommandBuffer cmd = pn_vk_standalone_begin(sa);
        if (f == 0) pn_vk_cmd_upload_model(model, cmd);
        // Last frame's output was read by the host; this frame's is read by the host too.
        const pn_vk_sync sync{VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT, VK_PIPELINE_STAGE_HOST_BIT,
                              VK_ACCESS_HOST_READ_BIT};
        if ((r = pn_vk_cmd_evaluate(batch, cmd, npcs, M, &sync)) != PN_VK_OK) return fail("evaluate", r);
        uint64_t ns = 0;
        if ((r = pn_vk_standalone_submit_wait(sa, &ns)) != PN_VK_OK) return fail("submit", r);
        if (f == 0) pn_vk_model_release_staging(model);
        else gpu_ns_total += ns;  // frame 0 includes the upload
    }

    // Read the last frame back and check it against the CPU path (pn_evaluate_batch_dense).
    const float* gpu = (const float*)out.mapped;
    std::vector<float> cpu((size_t)npcs * N * 3), w((size_t)npcs * M);
    const float t = (frames - 1) / 60.f;
    for (uint32_t n = 0; n < npcs; ++n) {
        float s, v;
        breath(n, t, &s, &v);
        pn_weights(&baked, s, v, &w[(size_t)n * M], M);
    }
    pn_evaluate_batch_dense(&baked, w.data(), M, M, npcs, nullptr, 0, cpu.data(), 12, (size_t)N * 12);
    double worst = 0, peak = 0;
    for (size_t i = 0; i < cpu.size(); ++i) {
        worst = std::fmax(worst, std::fabs((double)gpu[i] - cpu[i]));
        peak = std::fmax(peak, std::fabs((double)cpu[i]));
    }
    std::printf("device: %s\n", pn_vk_standalone_device_name(sa));
    std::printf("asset: %u vertices (%u move), %u bases; crowd: %u NPCs, %u frames\n", N, pn_baked_affected_count(&baked), M,
                npcs, frames);
    if (frames > 1)
        std::printf("GPU time per frame: %.1f us for %u NPCs (%.2f us per NPC)\n", gpu_ns_total / 1e3 / (frames - 1), npcs,
                    gpu_ns_total / 1e3 / (frames - 1) / npcs);
    std::printf("frame %u read back: largest delta %.3f mm, largest |GPU - CPU| %.2e m\n", frames - 1, peak * 1e3, worst);

    pn_vk_batch_destroy(batch);
    pn_vk_buffer_destroy(ctx, &out);
    pn_vk_model_destroy(model);
    pn_vk_context_destroy(ctx);
    pn_vk_standalone_destroy(sa);
    return worst <= 1e-5 ? 0 : 1;
}
