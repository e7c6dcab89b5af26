// Shared helpers for the Vulkan tests: a standalone device with a debug messenger that collects
// every warning and error, asset builders, and "evaluate on the GPU / on the CPU scalar
// reference with the same buffer layout" helpers.
#pragma once

#include "pn_volk.h"  // first: the library's renamed volk pointers, before any Vulkan header

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "../ci.hpp"
#include "../support.hpp"
#include "pneuma/vulkan.h"

namespace pneuma_vk_test {

using pneuma_test::Asset;

// Bound of the issue: GPU output equals the CPU scalar reference within 1e-5 m.
constexpr double kBound = 1e-5;
// Written into every output buffer before an evaluation, on both sides: elements neither
// path writes must keep it.
constexpr float kSentinel = 12345.f;

inline bool env_set(const char* name) {
    const char* v = std::getenv(name);
    return v && *v && std::strcmp(v, "0") != 0;
}

struct Messages {
    std::mutex mutex;
    std::vector<std::string> text;
};

inline VKAPI_ATTR VkBool32 VKAPI_CALL on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                 VkDebugUtilsMessageTypeFlagsEXT, const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                 void* user) {
    auto* m = (Messages*)user;
    // The loader's own notices (e.g. "env var VK_INSTANCE_LAYERS defined and adding layers")
    // are not findings about this code: only its errors count.
    if (severity < VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT && data && data->pMessageIdName &&
        std::strcmp(data->pMessageIdName, "Loader Message") == 0)
        return VK_FALSE;
    std::lock_guard<std::mutex> lock(m->mutex);
    const char* kind = severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error" : "warning";
    m->text.push_back(std::string(kind) + ": " + (data && data->pMessage ? data->pMessage : "?"));
    return VK_FALSE;
}

// A standalone device and a context on it. PNEUMA_VK_VALIDATION=1 (set by the validation CTest
// entry, together with VK_INSTANCE_LAYERS) turns on the Khronos validation layer with
// synchronization validation; every message of severity warning or error fails the test.
struct Gpu {
    pn_vk_standalone* sa = nullptr;
    pn_vk_context* ctx = nullptr;
    Messages messages;
    bool validation = env_set("PNEUMA_VK_VALIDATION");

    // Returns false (and says why) when no Vulkan implementation exists; the caller returns.
    // PNEUMA_VK_REQUIRE=1 (set by CTest where lavapipe is installed) or CI=true (where a skip is
    // a failure, ../ci.hpp) turns that into a failure.
    bool open(VkDeviceSize max_storage_range = 0, const VkAllocationCallbacks* host = nullptr) {
        pn_vk_standalone_desc d{};
        d.enable_validation = validation ? 1 : 0;
        d.debug_callback = &on_message;
        d.debug_user = &messages;
        const pn_vk_result r = pn_vk_standalone_create(&d, &sa);
        if (r == PN_VK_ERROR_NO_VULKAN || r == PN_VK_ERROR_NO_DEVICE) {
            // The failures print no PNEUMA_VK_SKIP: CTest's SKIP_REGULAR_EXPRESSION would turn them
            // into skips again.
            const std::string why = std::string("no Vulkan implementation: ") + pn_vk_result_message(r);
            if (env_set("PNEUMA_VK_REQUIRE")) FAIL("PNEUMA_VK_REQUIRE is set (lavapipe is installed) but " << why);
            if (pneuma_test::in_ci()) FAIL("CI=true, where a skip is a failure: " << why);
            std::fprintf(stderr, "PNEUMA_VK_SKIP: %s\n", why.c_str());
            MESSAGE("PNEUMA_VK_SKIP: " << why);
            return false;
        }
        REQUIRE_MESSAGE(r == PN_VK_OK, pn_vk_result_message(r));
        pn_vk_context_desc cd;
        pn_vk_standalone_context_desc(sa, &cd);
        cd.max_storage_range = max_storage_range;
        cd.host_allocator = host;
        const pn_vk_result rc = pn_vk_context_create(&cd, &ctx);
        REQUIRE_MESSAGE(rc == PN_VK_OK, pn_vk_result_message(rc));
        return true;
    }

    // Destroys everything, then checks that the layers (and loader) reported nothing.
    void close() {
        pn_vk_context_destroy(ctx);
        ctx = nullptr;
        pn_vk_standalone_destroy(sa);
        sa = nullptr;
        std::lock_guard<std::mutex> lock(messages.mutex);
        for (const std::string& t : messages.text) MESSAGE(t);
        CHECK_MESSAGE(messages.text.empty(), "Vulkan reported " << messages.text.size() << " warnings/errors");
        messages.text.clear();
    }
    ~Gpu() {
        if (sa) close();
    }

    VkCommandBuffer begin() { return pn_vk_standalone_begin(sa); }
    void submit() { REQUIRE(pn_vk_standalone_submit_wait(sa, nullptr) == PN_VK_OK); }

    pn_vk_model* upload(const pn_baked& b) {
        pn_vk_model* m = nullptr;
        const pn_vk_result r = pn_vk_model_create(ctx, &b, &m);
        REQUIRE_MESSAGE(r == PN_VK_OK, pn_vk_result_message(r));
        REQUIRE(pn_vk_cmd_upload_model(m, begin()) == PN_VK_OK);
        submit();
        pn_vk_model_release_staging(m);
        return m;
    }
};

// An asset of `vertices` vertices with exactly `affected` random ones moving, random bases,
// normal bases, a random linear-in-v table and random rest positions (0.5..1.3 m).
inline bool random_asset(Asset& a, uint32_t vertices, uint32_t affected, uint32_t bases, uint32_t storage, uint32_t seed,
                         bool normals = true) {
    return pneuma_test::make_random_asset(a, vertices, affected, bases, storage, seed, normals, /*random_rest=*/true);
}

// One evaluation, described once and run on both paths with the same buffer layout.
struct Eval {
    uint32_t output = PN_VK_OUTPUT_DENSE;
    bool normals = false;
    bool rest = false;  // dense only: rest + delta
    uint32_t npcs = 1;
    uint32_t k = 0;
    uint32_t out_stride = 12;  // bytes
    uint32_t npc_stride = 0;   // bytes; 0 = packed
    uint32_t out_offset = 0;   // bytes before NPC 0's first element
    uint32_t weight_stride = 0;  // floats; 0 = basis_count
    bool device_weights = false;  // device-local weights written with pn_vk_cmd_write_weights
    std::vector<float> weights;   // npcs x weight_stride
};

inline uint32_t items(const pn_baked& b, const Eval& e) {
    return e.output == PN_VK_OUTPUT_DENSE ? pn_baked_vertex_count(&b) : pn_baked_affected_count(&b);
}
inline uint32_t npc_stride_of(const pn_baked& b, const Eval& e) {
    return e.npc_stride ? e.npc_stride : items(b, e) * e.out_stride;
}
inline size_t out_floats(const pn_baked& b, const Eval& e) {
    return (e.out_offset + size_t(e.npcs) * npc_stride_of(b, e) + 16) / 4;
}

// Fills e.weights from (s, v) points spread over the control range (first k used).
inline void fill_weights(const pn_baked& b, Eval& e, uint32_t seed) {
    const uint32_t M = pn_baked_basis_count(&b), ws = e.weight_stride ? e.weight_stride : M;
    e.weights.assign(size_t(e.npcs) * ws, -999.f);  // padding between NPCs must never be read
    for (uint32_t n = 0; n < e.npcs; ++n) {
        const float s = std::fmod(0.137f * float(n + seed), 1.f), v = -1.f + std::fmod(0.71f * float(n + 2 * seed), 4.f);
        REQUIRE(pn_weights(&b, s, v, &e.weights[size_t(n) * ws], M) == PN_OK);
    }
}

// The CPU scalar reference into a buffer laid out like the GPU's output.
inline std::vector<float> cpu_eval(const Asset& a, const Eval& e) {
    const pn_baked& b = a.baked;
    const uint32_t M = pn_baked_basis_count(&b), ws = e.weight_stride ? e.weight_stride : M;
    std::vector<float> out(out_floats(b, e), kSentinel);
    REQUIRE(pn_set_isa(PN_ISA_SCALAR) == PN_OK);
    float* base = (float*)((char*)out.data() + e.out_offset);
    const size_t ns = npc_stride_of(b, e);
    const uint32_t flags = e.normals ? PN_EVAL_NORMALS : 0;
    if (e.npcs > 1 && !e.normals) {  // the batch entry points (positions only on the CPU)
        if (e.output == PN_VK_OUTPUT_DENSE)
            REQUIRE(pn_evaluate_batch_dense(&b, e.weights.data(), ws, e.k, e.npcs, e.rest ? a.rest.data() : nullptr, 12, base,
                                            e.out_stride, ns) == PN_OK);
        else
            REQUIRE(pn_evaluate_batch(&b, e.weights.data(), ws, e.k, e.npcs, base, e.out_stride, ns) == PN_OK);
    } else {
        for (uint32_t n = 0; n < e.npcs; ++n) {
            float* o = (float*)((char*)base + n * ns);
            const float* w = &e.weights[size_t(n) * ws];
            if (e.output == PN_VK_OUTPUT_DENSE) {
                pn_eval_job job{&b, w, e.k, flags, e.rest ? a.rest.data() : nullptr, 12, o, e.out_stride, pn_baked_vertex_count(&b)};
                REQUIRE(pn_evaluate(&job) == PN_OK);
            } else {
                REQUIRE(pn_evaluate_sparse(&b, w, e.k, flags, o, e.out_stride, pn_baked_affected_count(&b)) == PN_OK);
            }
        }
    }
    pn_set_isa(PN_ISA_AUTO);
    return out;
}

// The same evaluation on the GPU: one batch, one pn_vk_cmd_evaluate, read back.
inline std::vector<float> gpu_eval(Gpu& g, pn_vk_model* model, const Asset& a, const Eval& e, uint32_t* sets = nullptr) {
    const pn_baked& b = a.baked;
    (void)b;
    const size_t floats = out_floats(b, e);
    pn_vk_buffer out{}, rest{}, weights{};
    REQUIRE(pn_vk_buffer_create(g.ctx, floats * 4, 0, PN_VK_MEMORY_READBACK, &out) == PN_VK_OK);
    std::fill((float*)out.mapped, (float*)out.mapped + floats, kSentinel);
    pn_vk_batch_desc d{};
    d.model = model;
    d.max_npcs = e.npcs;
    d.output = e.output;
    d.flags = e.normals ? PN_VK_BATCH_NORMALS : 0;
    d.weight_stride = e.weight_stride;
    d.out = {out.buffer, e.out_offset, floats * 4 - e.out_offset};
    d.out_stride = e.out_stride;
    d.out_npc_stride = npc_stride_of(b, e);
    if (e.rest) {
        REQUIRE(pn_vk_buffer_create(g.ctx, a.rest.size() * 4, 0, PN_VK_MEMORY_UPLOAD, &rest) == PN_VK_OK);
        std::memcpy(rest.mapped, a.rest.data(), a.rest.size() * 4);
        d.rest = {rest.buffer, 0, rest.size};
        d.rest_stride = 12;
    }
    if (e.device_weights) {
        REQUIRE(pn_vk_buffer_create(g.ctx, e.weights.size() * 4, 0, PN_VK_MEMORY_DEVICE, &weights) == PN_VK_OK);
        d.weights = {weights.buffer, 0, weights.size};
    }
    pn_vk_batch* batch = nullptr;
    const pn_vk_result r = pn_vk_batch_create(g.ctx, &d, &batch);
    REQUIRE_MESSAGE(r == PN_VK_OK, pn_vk_result_message(r));
    if (sets) *sets = pn_vk_batch_set_count(batch);
    VkCommandBuffer cmd = g.begin();
    if (e.device_weights) {
        REQUIRE(pn_vk_batch_weights(batch) == nullptr);
        REQUIRE(pn_vk_cmd_write_weights(batch, cmd, e.weights.data(), e.npcs) == PN_VK_OK);
    } else {
        std::memcpy(pn_vk_batch_weights(batch), e.weights.data(), e.weights.size() * 4);
    }
    const pn_vk_sync sync{0, 0, VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT};
    REQUIRE(pn_vk_cmd_evaluate(batch, cmd, e.npcs, e.k, &sync) == PN_VK_OK);
    g.submit();
    std::vector<float> result((const float*)out.mapped, (const float*)out.mapped + floats);
    pn_vk_batch_destroy(batch);
    pn_vk_buffer_destroy(g.ctx, &out);
    pn_vk_buffer_destroy(g.ctx, &rest);
    pn_vk_buffer_destroy(g.ctx, &weights);
    return result;
}

// Largest |gpu - cpu| over every float of the buffers (sentinels included: they must match exactly).
inline double max_diff(const std::vector<float>& x, const std::vector<float>& y) {
    REQUIRE(x.size() == y.size());
    double e = 0;
    for (size_t i = 0; i < x.size(); ++i) {
        if ((x[i] == kSentinel) != (y[i] == kSentinel)) return INFINITY;
        e = std::max(e, (double)std::fabs(x[i] - y[i]));
    }
    return e;
}

}  // namespace pneuma_vk_test
