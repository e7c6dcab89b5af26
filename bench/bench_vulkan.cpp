// The Vulkan evaluator: recording cost, dispatch overhead and throughput, with the CPU batch
// path on the same workload beside it. On lavapipe (software Vulkan) these numbers are for the
// record only; scripts/gpu-bench.sh runs this binary unchanged on a real GPU.
//
//   BM_VkRecordFrame      CPU time to record one crowd evaluation (begin + pn_vk_cmd_evaluate + end)
//   BM_VkDispatchOverhead one tiny evaluation submitted and waited for (wall time per frame)
//   BM_VkThroughput       GPU time (timestamps) of one crowd evaluation; items = NPC vertices written
//   BM_CpuBatch           the same crowd with pn_evaluate_batch / pn_evaluate_batch_dense (active ISA)
#include <benchmark/benchmark.h>

#include "pn_volk.h"  // raw command-buffer calls through the library's loaded pointers

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "pneuma/baker/baked_writer.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/synthetic_asset.hpp"
#include "pneuma/pneuma.h"
#include "pneuma/vulkan.h"

namespace {

struct Asset {
    pneuma::baker::AlignedBytes bytes;
    pn_baked baked{};
    std::vector<float> rest;
};

// The synthetic character of the CPU benchmarks: 10k vertices, 35% moving, 20 bases.
std::unique_ptr<Asset> make_asset(uint32_t storage, uint32_t vertices = 10000) {
    auto a = std::make_unique<Asset>();
    pneuma::baker::SyntheticAssetOptions o;
    o.vertex_count = vertices;
    o.basis_count = 20;
    const auto raw = pneuma::baker::make_synthetic_baked(o, &a->rest);
    pneuma::baker::BakeWriteOptions wo;
    wo.storage = storage;
    std::vector<uint8_t> out;
    if (!pneuma::baker::write_baked(raw, wo, out)) return nullptr;
    a->bytes = pneuma::baker::AlignedBytes(out.data(), out.size());
    if (pn_baked_load(a->bytes.data(), a->bytes.size(), &a->baked) != PN_OK) return nullptr;
    return a;
}

struct Gpu {
    pn_vk_standalone* sa = nullptr;
    pn_vk_context* ctx = nullptr;
    pn_vk_context_desc desc{};
    std::string why;
    Gpu() {
        const pn_vk_result r = pn_vk_standalone_create(nullptr, &sa);
        if (r != PN_VK_OK) {
            why = pn_vk_result_message(r);
            return;
        }
        pn_vk_standalone_context_desc(sa, &desc);
        if (pn_vk_context_create(&desc, &ctx) != PN_VK_OK) why = "context creation failed";
        benchmark::AddCustomContext("vulkan_device", pn_vk_standalone_device_name(sa));
    }
    ~Gpu() {
        pn_vk_context_destroy(ctx);
        pn_vk_standalone_destroy(sa);
    }
};

Gpu& gpu() {
    static Gpu g;
    return g;
}
// Created before benchmark_main prints its context, so the device name is part of it.
const bool kGpuCreated = (gpu(), true);

// A model and a crowd batch on the GPU; the output is device-local, as in an engine.
struct Crowd {
    pn_vk_model* model = nullptr;
    pn_vk_batch* batch = nullptr;
    pn_vk_buffer out{}, rest{};
    uint32_t items = 0;
    bool ok = false;
    Crowd(const Asset& a, uint32_t npcs, uint32_t output) {
        Gpu& g = gpu();
        if (pn_vk_model_create(g.ctx, &a.baked, &model) != PN_VK_OK) return;
        pn_vk_cmd_upload_model(model, pn_vk_standalone_begin(g.sa));
        pn_vk_standalone_submit_wait(g.sa, nullptr);
        pn_vk_model_release_staging(model);
        items = output == PN_VK_OUTPUT_DENSE ? pn_baked_vertex_count(&a.baked) : pn_baked_affected_count(&a.baked);
        const VkDeviceSize bytes = pn_vk_batch_output_bytes(model, output, npcs, 12, (VkDeviceSize)items * 12);
        if (pn_vk_buffer_create(g.ctx, bytes, 0, PN_VK_MEMORY_DEVICE, &out) != PN_VK_OK) return;
        pn_vk_batch_desc d{};
        d.model = model;
        d.max_npcs = npcs;
        d.output = output;
        d.out = {out.buffer, 0, out.size};
        d.out_stride = 12;
        d.out_npc_stride = (VkDeviceSize)items * 12;
        if (output == PN_VK_OUTPUT_DENSE) {
            if (pn_vk_buffer_create(g.ctx, a.rest.size() * 4, 0, PN_VK_MEMORY_UPLOAD, &rest) != PN_VK_OK) return;
            std::memcpy(rest.mapped, a.rest.data(), a.rest.size() * 4);
            d.rest = {rest.buffer, 0, rest.size};
            d.rest_stride = 12;
        }
        if (pn_vk_batch_create(g.ctx, &d, &batch) != PN_VK_OK) return;
        const uint32_t M = pn_baked_basis_count(&a.baked);
        float* w = pn_vk_batch_weights(batch);
        for (uint32_t n = 0; n < npcs; ++n) pn_weights(&a.baked, 0.1f + 0.8f * (n % 7) / 7.f, 0.3f * (n % 9), w + (size_t)n * M, M);
        ok = true;
    }
    ~Crowd() {
        Gpu& g = gpu();
        pn_vk_batch_destroy(batch);
        pn_vk_buffer_destroy(g.ctx, &out);
        pn_vk_buffer_destroy(g.ctx, &rest);
        pn_vk_model_destroy(model);
    }
};

const pn_vk_sync kSync{VK_PIPELINE_STAGE_VERTEX_INPUT_BIT, 0, VK_PIPELINE_STAGE_VERTEX_INPUT_BIT,
                       VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT};

bool skip_without_gpu(benchmark::State& state) {
    if (gpu().ctx) return false;
    state.SkipWithError(("no Vulkan device: " + gpu().why).c_str());
    return true;
}

void BM_VkRecordFrame(benchmark::State& state) {
    if (skip_without_gpu(state)) return;
    Gpu& g = gpu();
    auto asset = make_asset(PN_STORAGE_INT16);
    Crowd crowd(*asset, (uint32_t)state.range(0), PN_VK_OUTPUT_DENSE);
    if (!crowd.ok) return state.SkipWithError("setup failed");
    VkCommandPoolCreateInfo pi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pi.queueFamilyIndex = g.desc.queue_family;
    VolkDeviceTable vk;
    volkLoadDeviceTable(&vk, g.desc.device);
    VkCommandPool pool;
    vk.vkCreateCommandPool(g.desc.device, &pi, nullptr, &pool);
    VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    ai.commandPool = pool;
    ai.commandBufferCount = 1;
    VkCommandBuffer cmd;
    vk.vkAllocateCommandBuffers(g.desc.device, &ai, &cmd);
    const uint32_t M = pn_baked_basis_count(&asset->baked);
    for (auto _ : state) {
        vk.vkResetCommandBuffer(cmd, 0);
        VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
        vk.vkBeginCommandBuffer(cmd, &bi);
        pn_vk_cmd_evaluate(crowd.batch, cmd, (uint32_t)state.range(0), M, &kSync);
        vk.vkEndCommandBuffer(cmd);
    }
    vk.vkDestroyCommandPool(g.desc.device, pool, nullptr);
}

void BM_VkDispatchOverhead(benchmark::State& state) {
    if (skip_without_gpu(state)) return;
    Gpu& g = gpu();
    auto asset = make_asset(PN_STORAGE_INT16, 100);  // one ring: the smallest synthetic character
    Crowd crowd(*asset, 1, PN_VK_OUTPUT_SPARSE);
    if (!crowd.ok) return state.SkipWithError("setup failed");
    const uint32_t M = pn_baked_basis_count(&asset->baked);
    uint64_t gpu_ns = 0;
    for (auto _ : state) {
        VkCommandBuffer cmd = pn_vk_standalone_begin(g.sa);
        pn_vk_cmd_evaluate(crowd.batch, cmd, 1, M, &kSync);
        uint64_t ns = 0;
        pn_vk_standalone_submit_wait(g.sa, &ns);
        gpu_ns += ns;
    }
    state.counters["gpu_us"] = benchmark::Counter((double)gpu_ns / 1e3 / (double)state.iterations());
}

// Args: storage (0 float32, 1 int16), output (0 dense onto rest, 1 sparse), NPCs.
void BM_VkThroughput(benchmark::State& state) {
    if (skip_without_gpu(state)) return;
    Gpu& g = gpu();
    const uint32_t storage = (uint32_t)state.range(0), output = (uint32_t)state.range(1), npcs = (uint32_t)state.range(2);
    auto asset = make_asset(storage);
    Crowd crowd(*asset, npcs, output);
    if (!crowd.ok) return state.SkipWithError("setup failed");
    const uint32_t M = pn_baked_basis_count(&asset->baked);
    double wall = 0;
    for (auto _ : state) {
        const auto t0 = std::chrono::steady_clock::now();
        VkCommandBuffer cmd = pn_vk_standalone_begin(g.sa);
        pn_vk_cmd_evaluate(crowd.batch, cmd, npcs, M, &kSync);
        uint64_t ns = 0;
        pn_vk_standalone_submit_wait(g.sa, &ns);
        const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        wall += w;
        state.SetIterationTime(ns ? (double)ns * 1e-9 : w);  // GPU time when the queue has timestamps
    }
    const double items = (double)npcs * crowd.items;
    state.SetItemsProcessed((int64_t)(items * (double)state.iterations()));
    state.SetBytesProcessed((int64_t)(items * 12 * (double)state.iterations()));  // output written
    state.counters["wall_us"] = benchmark::Counter(wall * 1e6 / (double)state.iterations());
    state.counters["sets"] = pn_vk_batch_set_count(crowd.batch);
}

void BM_CpuBatch(benchmark::State& state) {
    const uint32_t storage = (uint32_t)state.range(0), output = (uint32_t)state.range(1), npcs = (uint32_t)state.range(2);
    auto asset = make_asset(storage);
    if (!asset) return state.SkipWithError("setup failed");
    const pn_baked& b = asset->baked;
    const uint32_t M = pn_baked_basis_count(&b);
    const uint32_t items = output == 0 ? pn_baked_vertex_count(&b) : pn_baked_affected_count(&b);
    std::vector<float> w((size_t)npcs * M), out((size_t)npcs * items * 3);
    for (uint32_t n = 0; n < npcs; ++n) pn_weights(&b, 0.1f + 0.8f * (n % 7) / 7.f, 0.3f * (n % 9), &w[(size_t)n * M], M);
    for (auto _ : state) {
        if (output == 0)
            pn_evaluate_batch_dense(&b, w.data(), M, M, npcs, asset->rest.data(), 12, out.data(), 12, (size_t)items * 12);
        else
            pn_evaluate_batch(&b, w.data(), M, M, npcs, out.data(), 12, (size_t)items * 12);
        benchmark::DoNotOptimize(out.data());
    }
    state.SetItemsProcessed((int64_t)((double)npcs * items * (double)state.iterations()));
    state.SetBytesProcessed((int64_t)((double)npcs * items * 12 * (double)state.iterations()));
    state.SetLabel(pn_isa_name(pn_active_isa()));
}

void crowd_args(benchmark::internal::Benchmark* b) {
    b->ArgNames({"int16", "sparse", "npcs"});
    for (int storage : {1, 0})
        for (int output : {0, 1})
            for (int npcs : {1, 16, 256, 1024}) b->Args({storage, output, npcs});
}

BENCHMARK(BM_VkRecordFrame)->ArgName("npcs")->Arg(1)->Arg(1024);
BENCHMARK(BM_VkDispatchOverhead)->UseRealTime();
BENCHMARK(BM_VkThroughput)->Apply(crowd_args)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CpuBatch)->Apply(crowd_args)->Unit(benchmark::kMicrosecond);

}  // namespace
