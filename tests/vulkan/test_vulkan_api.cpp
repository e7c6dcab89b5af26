// The engine-facing contract: frames that change only the weights, no host allocation in
// per-frame calls, the caller's allocators used for everything, distinct error codes, and
// (under the validation CTest entry) a validation layer that is really active.
#include <malloc.h>

#include <atomic>
#include <cstring>

#include "../alloc_counter.hpp"
#include "vk_support.hpp"

using namespace pneuma_vk_test;

namespace {

// VkAllocationCallbacks that count live and total allocations.
struct CountingHost {
    std::atomic<long> total{0}, live{0};
    VkAllocationCallbacks cb{};
    CountingHost() {
        cb.pUserData = this;
        cb.pfnAllocation = [](void* u, size_t size, size_t align, VkSystemAllocationScope) -> void* {
            auto* h = (CountingHost*)u;
            h->total++;
            h->live++;
            const size_t a = align < 16 ? 16 : align;
            return std::aligned_alloc(a, (size + a - 1) / a * a);
        };
        cb.pfnReallocation = [](void* u, void* p, size_t size, size_t align, VkSystemAllocationScope s) -> void* {
            auto* h = (CountingHost*)u;
            if (!p) return h->cb.pfnAllocation(u, size, align, s);
            if (size == 0) {
                h->cb.pfnFree(u, p);
                return nullptr;
            }
            void* q = h->cb.pfnAllocation(u, size, align, s);
            if (!q) return nullptr;
            const size_t old_size = malloc_usable_size(p);
            std::memcpy(q, p, old_size < size ? old_size : size);
            h->cb.pfnFree(u, p);
            return q;
        };
        cb.pfnFree = [](void* u, void* p) {
            if (!p) return;
            ((CountingHost*)u)->live--;
            std::free(p);
        };
    }
};

// Device allocator hooks that forward to a plain vkAllocateMemory per buffer and count calls.
struct CountingDevice {
    pn_vk_context* ctx = nullptr;
    pn_vk_standalone* sa = nullptr;
    int created = 0, destroyed = 0;
    PFN_vkCreateBuffer create = nullptr;
    PFN_vkDestroyBuffer destroy = nullptr;
    PFN_vkGetBufferMemoryRequirements reqs = nullptr;
    PFN_vkAllocateMemory alloc = nullptr;
    PFN_vkFreeMemory free_mem = nullptr;
    PFN_vkBindBufferMemory bind = nullptr;
    PFN_vkMapMemory map = nullptr;
    VkDevice device = VK_NULL_HANDLE;
    VkPhysicalDeviceMemoryProperties mp{};
};

// The Vulkan implementation's share of the process-wide count: the SDK's loader entry point is
// wrapped (pn_vk_context_desc::get_instance_proc_addr) so that every vkCmd* function the SDK
// records with counts the allocations made inside the driver while it runs. lavapipe, the CI
// device, records commands into heap-allocated lists, so vkCmd* calls allocate there; what the
// SDK's own code allocates is the process-wide count minus that.
std::atomic<long> g_driver_allocations{0};
PFN_vkGetInstanceProcAddr g_real_gipa = nullptr;
PFN_vkGetDeviceProcAddr g_real_gdpa = nullptr;

template <int I, class F>
struct DriverHook;
template <int I, class... A>
struct DriverHook<I, void(VKAPI_PTR*)(A...)> {
    static inline void(VKAPI_PTR* real)(A...) = nullptr;
    static void VKAPI_CALL call(A... a) {
        const long before = pneuma_test::g_allocations.load();
        real(a...);
        g_driver_allocations += pneuma_test::g_allocations.load() - before;
    }
};

#define PN_DRIVER_HOOK(fn, i)                                    \
    if (std::strcmp(name, #fn) == 0) {                           \
        DriverHook<i, PFN_##fn>::real = (PFN_##fn)f;             \
        return (PFN_vkVoidFunction)&DriverHook<i, PFN_##fn>::call; \
    }

PFN_vkVoidFunction VKAPI_CALL hooked_device_proc(VkDevice device, const char* name) {
    const PFN_vkVoidFunction f = g_real_gdpa(device, name);
    if (!f) return f;
    PN_DRIVER_HOOK(vkCmdPipelineBarrier, 0)
    PN_DRIVER_HOOK(vkCmdBindPipeline, 1)
    PN_DRIVER_HOOK(vkCmdBindDescriptorSets, 2)
    PN_DRIVER_HOOK(vkCmdPushConstants, 3)
    PN_DRIVER_HOOK(vkCmdDispatch, 4)
    PN_DRIVER_HOOK(vkCmdUpdateBuffer, 5)
    PN_DRIVER_HOOK(vkCmdCopyBuffer, 6)
    PN_DRIVER_HOOK(vkCmdFillBuffer, 7)
    return f;
}
#undef PN_DRIVER_HOOK

PFN_vkVoidFunction VKAPI_CALL hooked_instance_proc(VkInstance instance, const char* name) {
    const PFN_vkVoidFunction f = g_real_gipa(instance, name);
    if (f && std::strcmp(name, "vkGetDeviceProcAddr") == 0) {
        g_real_gdpa = (PFN_vkGetDeviceProcAddr)f;
        return (PFN_vkVoidFunction)&hooked_device_proc;
    }
    return f;
}

}  // namespace

TEST_CASE("vulkan: frames change only the weights and per-frame calls allocate no host memory") {
    CountingHost host;
    Gpu g;
    // The context loads Vulkan through hooked_instance_proc: the loader's entry point, which the
    // standalone device loaded into volk's pointer (the library's, renamed by pn_volk.h).
    g.wrap_loader = [](PFN_vkGetInstanceProcAddr real) {
        if (real != &hooked_instance_proc) g_real_gipa = real;
        return &hooked_instance_proc;
    };
    if (!g.open(0, &host.cb)) return;
    REQUIRE(bool(g_real_gipa));
    Asset a;
    pneuma::baker::SyntheticAssetOptions o;
    o.vertex_count = 2000;
    o.basis_count = 10;
    REQUIRE(pneuma_test::build(a, o, PN_STORAGE_INT16));
    const long before_model = host.total.load();
    pn_vk_model* model = nullptr;
    REQUIRE(pn_vk_model_create(g.ctx, &a.baked, &model) == PN_VK_OK);
    CHECK(host.total.load() > before_model);  // the SDK's objects come from the caller's callbacks
    const uint32_t npcs = 9, M = pn_baked_basis_count(&a.baked), N = pn_baked_vertex_count(&a.baked);
    pn_vk_buffer out{}, rest{};
    REQUIRE(pn_vk_buffer_create(g.ctx, size_t(npcs) * N * 12, 0, PN_VK_MEMORY_READBACK, &out) == PN_VK_OK);
    REQUIRE(pn_vk_buffer_create(g.ctx, size_t(N) * 12, 0, PN_VK_MEMORY_UPLOAD, &rest) == PN_VK_OK);
    std::memcpy(rest.mapped, a.rest.data(), size_t(N) * 12);
    pn_vk_batch_desc d{};
    d.model = model;
    d.max_npcs = npcs;
    d.out = {out.buffer, 0, out.size};
    d.out_stride = 12;
    d.out_npc_stride = size_t(N) * 12;
    d.rest = {rest.buffer, 0, rest.size};
    d.rest_stride = 12;
    pn_vk_batch* batch = nullptr;
    REQUIRE(pn_vk_batch_create(g.ctx, &d, &batch) == PN_VK_OK);
    float* w = pn_vk_batch_weights(batch);
    REQUIRE(w != nullptr);

    long per_frame_sdk = 0, per_frame_any = 0, per_frame_driver = 0, write_any = 0, write_driver = 0;
    int failures = 0;
    for (int frame = 0; frame < 4; ++frame) {
        Eval e;
        e.rest = true;
        e.npcs = npcs;
        e.k = frame == 3 ? 4 : M;  // level of detail may change per frame too
        fill_weights(a.baked, e, 10 * frame);
        std::memcpy(w, e.weights.data(), e.weights.size() * 4);
        VkCommandBuffer cmd = g.begin();
        // Frame 0 uploads the bases in the same command buffer as its evaluation: the upload's
        // barrier is then all that orders the copies before the shader reads (checked by
        // synchronization validation in the validation run).
        if (frame == 0) REQUIRE(pn_vk_cmd_upload_model(model, cmd) == PN_VK_OK);
        const pn_vk_sync sync{VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT, VK_PIPELINE_STAGE_HOST_BIT,
                              VK_ACCESS_HOST_READ_BIT};
        if (frame == 2) {  // the other per-frame path: the same weights again, through vkCmdUpdateBuffer
            const long sdk0 = host.total.load(), driver0 = g_driver_allocations.load();
            pneuma_test::AllocationScope scope;
            failures += pn_vk_batch_weights(batch) != w;
            failures += pn_vk_cmd_write_weights(batch, cmd, e.weights.data(), npcs) != PN_VK_OK;
            write_any += scope.stop();
            write_driver += g_driver_allocations.load() - driver0;
            per_frame_sdk += host.total.load() - sdk0;
        }
        const long sdk0 = host.total.load(), driver0 = g_driver_allocations.load();
        {
            pneuma_test::AllocationScope scope;
            failures += pn_vk_cmd_evaluate(batch, cmd, npcs, e.k, &sync) != PN_VK_OK;
            per_frame_any += scope.stop();
        }
        per_frame_driver += g_driver_allocations.load() - driver0;
        per_frame_sdk += host.total.load() - sdk0;
        g.submit();
        if (frame == 0) pn_vk_model_release_staging(model);
        std::vector<float> gpu((const float*)out.mapped, (const float*)out.mapped + size_t(npcs) * N * 3);
        gpu.resize(out_floats(a.baked, e), kSentinel);
        CHECK(max_diff(gpu, cpu_eval(a, e)) <= kBound);
    }
    CHECK(failures == 0);
    CHECK(per_frame_sdk == 0);
    MESSAGE("heap allocations anywhere in the process during 4 pn_vk_cmd_evaluate calls: " << per_frame_any << ", of them inside the "
            << "Vulkan implementation's vkCmd* functions: " << per_frame_driver << "; during pn_vk_cmd_write_weights: " << write_any
            << " (" << write_driver << " in the driver)" << std::string(pneuma_test::malloc_hooks_active() ? "" : " (malloc hooks inactive)"));
    // Process-wide: every heap allocation during the per-frame calls happens inside a Vulkan
    // command the SDK records (the driver's); the SDK's own code allocates none.
    CHECK(per_frame_any - per_frame_driver == 0);
    CHECK(write_any - write_driver == 0);
    pn_vk_batch_destroy(batch);
    pn_vk_buffer_destroy(g.ctx, &out);
    pn_vk_buffer_destroy(g.ctx, &rest);
    pn_vk_model_destroy(model);
    pn_vk_context_destroy(g.ctx);
    g.ctx = nullptr;
    CHECK(host.live.load() == 0);  // everything the SDK took from the callbacks was returned
    g.close();
}

namespace {
VkResult dev_create(void* user, const VkBufferCreateInfo* info, pn_vk_memory memory, VkBuffer* buffer, void** mapped,
                    void** allocation) {
    auto& c = *(CountingDevice*)user;
    VkResult r = c.create(c.device, info, nullptr, buffer);
    if (r != VK_SUCCESS) return r;
    VkMemoryRequirements req;
    c.reqs(c.device, *buffer, &req);
    const VkMemoryPropertyFlags want =
        memory == PN_VK_MEMORY_DEVICE ? 0 : VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    uint32_t type = 0;
    while (type < c.mp.memoryTypeCount &&
           !((req.memoryTypeBits & (1u << type)) && (c.mp.memoryTypes[type].propertyFlags & want) == want))
        ++type;
    VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO, nullptr, req.size, type};
    VkDeviceMemory mem = VK_NULL_HANDLE;
    r = c.alloc(c.device, &ai, nullptr, &mem);
    if (r == VK_SUCCESS) r = c.bind(c.device, *buffer, mem, 0);
    if (r == VK_SUCCESS && memory != PN_VK_MEMORY_DEVICE) r = c.map(c.device, mem, 0, VK_WHOLE_SIZE, 0, mapped);
    *allocation = (void*)mem;
    ++c.created;
    return r;
}
void dev_destroy(void* user, VkBuffer buffer, void* allocation) {
    auto& c = *(CountingDevice*)user;
    c.destroy(c.device, buffer, nullptr);
    c.free_mem(c.device, (VkDeviceMemory)allocation, nullptr);
    ++c.destroyed;
}
}  // namespace

TEST_CASE("vulkan: every device buffer the SDK makes comes from the caller's allocator") {
    Gpu g;
    if (!g.open()) return;
    pn_vk_context_desc cd;
    pn_vk_standalone_context_desc(g.sa, &cd);
    CountingDevice dev;
    dev.device = cd.device;
    dev.create = (PFN_vkCreateBuffer)vkGetDeviceProcAddr(cd.device, "vkCreateBuffer");
    dev.destroy = (PFN_vkDestroyBuffer)vkGetDeviceProcAddr(cd.device, "vkDestroyBuffer");
    dev.reqs = (PFN_vkGetBufferMemoryRequirements)vkGetDeviceProcAddr(cd.device, "vkGetBufferMemoryRequirements");
    dev.alloc = (PFN_vkAllocateMemory)vkGetDeviceProcAddr(cd.device, "vkAllocateMemory");
    dev.free_mem = (PFN_vkFreeMemory)vkGetDeviceProcAddr(cd.device, "vkFreeMemory");
    dev.bind = (PFN_vkBindBufferMemory)vkGetDeviceProcAddr(cd.device, "vkBindBufferMemory");
    dev.map = (PFN_vkMapMemory)vkGetDeviceProcAddr(cd.device, "vkMapMemory");
    vkGetPhysicalDeviceMemoryProperties(cd.physical_device, &dev.mp);
    pn_vk_allocator alloc{&dev, &dev_create, &dev_destroy};
    cd.device_allocator = &alloc;
    // The engine's own loader entry point instead of volk opening the system loader.
    cd.get_instance_proc_addr = vkGetInstanceProcAddr;
    pn_vk_context* ctx = nullptr;
    REQUIRE(pn_vk_context_create(&cd, &ctx) == PN_VK_OK);
    Asset a;
    REQUIRE(random_asset(a, 500, 200, 5, PN_STORAGE_FLOAT32, 3, true));
    pn_vk_model* model = nullptr;
    REQUIRE(pn_vk_model_create(ctx, &a.baked, &model) == PN_VK_OK);
    CHECK(dev.created == 4);  // runs/scales, bases, normal bases, staging
    pn_vk_model_release_staging(model);
    CHECK(dev.destroyed == 1);
    pn_vk_model_destroy(model);
    CHECK(dev.destroyed == dev.created);
    pn_vk_context_destroy(ctx);
    g.close();
}

TEST_CASE("vulkan: invalid arguments are refused with distinct codes") {
    for (int r = 0; r <= PN_VK_ERROR_COUNT_; ++r) CHECK(pn_vk_result_message((pn_vk_result)r) != nullptr);
    pn_vk_context* none = nullptr;
    CHECK(pn_vk_context_create(nullptr, &none) == PN_VK_ERROR_NULL_ARGUMENT);
    pn_vk_context_desc empty{};
    CHECK(pn_vk_context_create(&empty, &none) == PN_VK_ERROR_NULL_ARGUMENT);
    pn_vk_context_destroy(nullptr);
    pn_vk_model_destroy(nullptr);
    pn_vk_batch_destroy(nullptr);

    Gpu g;
    if (!g.open()) return;
    {
        pn_vk_context_desc cd;
        pn_vk_standalone_context_desc(g.sa, &cd);
        cd.max_storage_range = 100;
        pn_vk_context* c = nullptr;
        CHECK(pn_vk_context_create(&cd, &c) == PN_VK_ERROR_INVALID_ARGUMENT);
        cd.max_storage_range = 0;
        cd.queue_family = 999;
        CHECK(pn_vk_context_create(&cd, &c) == PN_VK_ERROR_UNSUPPORTED_DEVICE);
    }
    Asset a;
    REQUIRE(random_asset(a, 400, 100, 4, PN_STORAGE_INT16, 9, /*normals=*/false));
    pn_vk_model* model = nullptr;
    CHECK(pn_vk_model_create(g.ctx, nullptr, &model) == PN_VK_ERROR_NULL_ARGUMENT);
    REQUIRE(pn_vk_model_create(g.ctx, &a.baked, &model) == PN_VK_OK);
    pn_vk_buffer out{};
    REQUIRE(pn_vk_buffer_create(g.ctx, 400 * 12 * 2, 0, PN_VK_MEMORY_DEVICE, &out) == PN_VK_OK);
    pn_vk_buffer zero{};
    CHECK(pn_vk_buffer_create(g.ctx, 0, 0, PN_VK_MEMORY_DEVICE, &zero) == PN_VK_ERROR_INVALID_ARGUMENT);

    pn_vk_batch_desc d{};
    d.model = model;
    d.max_npcs = 2;
    d.out = {out.buffer, 0, out.size};
    d.out_stride = 12;
    d.out_npc_stride = 400 * 12;
    pn_vk_batch* b = nullptr;
    auto with = [&](auto edit) {
        pn_vk_batch_desc x = d;
        edit(x);
        pn_vk_batch* t = nullptr;
        const pn_vk_result r = pn_vk_batch_create(g.ctx, &x, &t);
        pn_vk_batch_destroy(t);
        return r;
    };
    CHECK(with([](pn_vk_batch_desc& x) { x.model = nullptr; }) == PN_VK_ERROR_NULL_ARGUMENT);
    CHECK(with([](pn_vk_batch_desc& x) { x.max_npcs = 0; }) == PN_VK_ERROR_INVALID_ARGUMENT);
    CHECK(with([](pn_vk_batch_desc& x) { x.output = 7; }) == PN_VK_ERROR_INVALID_ARGUMENT);
    CHECK(with([](pn_vk_batch_desc& x) { x.out_stride = 8; }) == PN_VK_ERROR_INVALID_ARGUMENT);
    CHECK(with([](pn_vk_batch_desc& x) { x.out_stride = 14; }) == PN_VK_ERROR_INVALID_ARGUMENT);
    CHECK(with([](pn_vk_batch_desc& x) { x.out_npc_stride = 12; }) == PN_VK_ERROR_INVALID_ARGUMENT);  // NPCs overlap
    CHECK(with([](pn_vk_batch_desc& x) { x.out.offset = 2; }) == PN_VK_ERROR_INVALID_ARGUMENT);
    CHECK(with([](pn_vk_batch_desc& x) { x.out.size -= 4; }) == PN_VK_ERROR_BUFFER_TOO_SMALL);
    CHECK(with([](pn_vk_batch_desc& x) { x.weight_stride = 2; }) == PN_VK_ERROR_INVALID_ARGUMENT);
    CHECK(with([](pn_vk_batch_desc& x) { x.flags = PN_VK_BATCH_NORMALS; }) == PN_VK_ERROR_NO_NORMALS);
    CHECK(with([](pn_vk_batch_desc& x) { x.flags = 8; }) == PN_VK_ERROR_INVALID_ARGUMENT);
    CHECK(with([&](pn_vk_batch_desc& x) {
              x.output = PN_VK_OUTPUT_SPARSE;
              x.rest = {out.buffer, 0, out.size};
              x.rest_stride = 12;
          }) == PN_VK_ERROR_INVALID_ARGUMENT);  // rest applies to dense output only
    CHECK(with([&](pn_vk_batch_desc& x) {
              x.weights = {out.buffer, 0, 8};
          }) == PN_VK_ERROR_BUFFER_TOO_SMALL);
    REQUIRE(pn_vk_batch_create(g.ctx, &d, &b) == PN_VK_OK);
    VkCommandBuffer cmd = g.begin();
    CHECK(pn_vk_cmd_evaluate(b, cmd, 1, 4, nullptr) == PN_VK_ERROR_NOT_UPLOADED);
    REQUIRE(pn_vk_cmd_upload_model(model, cmd) == PN_VK_OK);
    CHECK(pn_vk_cmd_evaluate(b, cmd, 3, 4, nullptr) == PN_VK_ERROR_INVALID_ARGUMENT);  // above max_npcs
    CHECK(pn_vk_cmd_evaluate(b, cmd, 1, 5, nullptr) == PN_VK_ERROR_INVALID_ARGUMENT);  // k above basis_count
    CHECK(pn_vk_cmd_evaluate(nullptr, cmd, 1, 4, nullptr) == PN_VK_ERROR_NULL_ARGUMENT);
    CHECK(pn_vk_cmd_evaluate(b, VK_NULL_HANDLE, 1, 4, nullptr) == PN_VK_ERROR_NULL_ARGUMENT);
    CHECK(pn_vk_cmd_write_weights(b, cmd, nullptr, 1) == PN_VK_ERROR_NULL_ARGUMENT);
    CHECK(pn_vk_cmd_write_weights(b, cmd, a.rest.data(), 3) == PN_VK_ERROR_INVALID_ARGUMENT);
    CHECK(pn_vk_cmd_evaluate(b, cmd, 0, 4, nullptr) == PN_VK_OK);  // nothing to do, nothing recorded
    g.submit();
    pn_vk_model_release_staging(model);
    CHECK(pn_vk_cmd_upload_model(model, g.begin()) == PN_VK_ERROR_INVALID_ARGUMENT);  // staging gone
    g.submit();
    pn_vk_batch_destroy(b);
    pn_vk_buffer_destroy(g.ctx, &out);
    pn_vk_model_destroy(model);
    g.close();
}

TEST_CASE("vulkan: the validation layer is active and its messages reach the tests") {
    Gpu g;
    if (!g.validation) {
        MESSAGE("not a validation run (PNEUMA_VK_VALIDATION unset): the CTest entry pneuma_vulkan_validation runs this");
        return;
    }
    if (!g.open()) return;
    // A deliberately invalid but harmless call: a buffer with no usage bits
    // (VUID-VkBufferCreateInfo-usage-requiredbitmask). The layer must report it.
    pn_vk_context_desc cd;
    pn_vk_standalone_context_desc(g.sa, &cd);
    auto create = (PFN_vkCreateBuffer)vkGetDeviceProcAddr(cd.device, "vkCreateBuffer");
    auto destroy = (PFN_vkDestroyBuffer)vkGetDeviceProcAddr(cd.device, "vkDestroyBuffer");
    VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bi.size = 64;
    bi.usage = 0;
    VkBuffer buf = VK_NULL_HANDLE;
    create(cd.device, &bi, nullptr, &buf);
    if (buf) destroy(cd.device, buf, nullptr);
    auto take = [&](const char* needle) {
        std::lock_guard<std::mutex> lock(g.messages.mutex);
        bool found = false;
        for (const std::string& t : g.messages.text) {
            MESSAGE("captured (expected): " << t.substr(0, 200));
            found = found || t.find(needle) != std::string::npos;
        }
        g.messages.text.clear();
        return found;
    };
    CHECK(take("VUID-VkBufferCreateInfo-usage-requiredbitmask"));

    // Synchronization validation is on too: a transfer write then a read of the same bytes
    // with no barrier between them must be reported as a read-after-write hazard.
    pn_vk_buffer a{}, b{};
    REQUIRE(pn_vk_buffer_create(g.ctx, 256, 0, PN_VK_MEMORY_DEVICE, &a) == PN_VK_OK);
    REQUIRE(pn_vk_buffer_create(g.ctx, 256, 0, PN_VK_MEMORY_DEVICE, &b) == PN_VK_OK);
    auto fill = (PFN_vkCmdFillBuffer)vkGetDeviceProcAddr(cd.device, "vkCmdFillBuffer");
    auto copy = (PFN_vkCmdCopyBuffer)vkGetDeviceProcAddr(cd.device, "vkCmdCopyBuffer");
    VkCommandBuffer cmd = g.begin();
    fill(cmd, a.buffer, 0, 256, 7u);
    const VkBufferCopy region{0, 0, 256};
    copy(cmd, a.buffer, b.buffer, 1, &region);
    g.submit();
    CHECK(take("SYNC-HAZARD-READ-AFTER-WRITE"));
    pn_vk_buffer_destroy(g.ctx, &a);
    pn_vk_buffer_destroy(g.ctx, &b);
    g.close();
}
