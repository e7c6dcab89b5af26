// GPU output equals the CPU scalar reference (pn_set_isa(PN_ISA_SCALAR) + pn_evaluate,
// pn_evaluate_sparse, pn_evaluate_batch, pn_evaluate_batch_dense) within 1e-5 m, element for
// element over the whole output buffer, for single and batched evaluation, edge sizes, both
// storages, rest positions, normals and level of detail.
#include <fstream>

#include "vk_support.hpp"

using namespace pneuma_vk_test;

TEST_CASE("vulkan: single NPC equals the scalar reference: dense, rest, sparse, normals, LOD, edge sizes, both storages") {
    Gpu g;
    if (!g.open()) return;
    MESSAGE("device: " << std::string(pn_vk_standalone_device_name(g.sa)));
    const uint32_t M = 7, N = 1200;
    int cases = 0;
    for (uint32_t storage : {PN_STORAGE_INT16, PN_STORAGE_FLOAT32})
        // 0 and 1 affected vertices, around the 32-slot block and the 64-wide workgroup, and a
        // large count that is not a multiple of either
        for (uint32_t affected : {0u, 1u, 31u, 32u, 33u, 63u, 64u, 65u, 1000u}) {
            Asset a;
            REQUIRE(random_asset(a, N, affected, M, storage, affected * 7 + storage));
            REQUIRE(pn_baked_affected_count(&a.baked) == affected);
            pn_vk_model* model = g.upload(a.baked);
            CHECK(pn_vk_model_chunk_count(model) == 1);
            for (uint32_t k : {M, 3u, 0u}) {
                struct Variant {
                    uint32_t output;
                    bool rest, normals;
                };
                for (Variant v : {Variant{PN_VK_OUTPUT_DENSE, false, false}, Variant{PN_VK_OUTPUT_DENSE, true, false},
                                  Variant{PN_VK_OUTPUT_SPARSE, false, false}, Variant{PN_VK_OUTPUT_DENSE, false, true},
                                  Variant{PN_VK_OUTPUT_SPARSE, false, true}}) {
                    Eval e;
                    e.output = v.output;
                    e.rest = v.rest;
                    e.normals = v.normals;
                    e.k = k;
                    fill_weights(a.baked, e, k + affected);
                    CAPTURE(storage);
                    CAPTURE(affected);
                    CAPTURE(k);
                    CAPTURE(v.output);
                    CAPTURE(v.rest);
                    CAPTURE(v.normals);
                    const std::vector<float> ref = cpu_eval(a, e), gpu = gpu_eval(g, model, a, e);
                    CHECK(max_diff(gpu, ref) <= kBound);
                    ++cases;
                }
            }
            pn_vk_model_destroy(model);
        }
    MESSAGE(cases << " GPU evaluations compared");
    g.close();
}

TEST_CASE("vulkan: batched NPCs in one dispatch equal pn_evaluate_batch and pn_evaluate_batch_dense") {
    Gpu g;
    if (!g.open()) return;
    for (uint32_t storage : {PN_STORAGE_INT16, PN_STORAGE_FLOAT32}) {
        pneuma::baker::SyntheticAssetOptions o;
        o.vertex_count = 3000;
        o.basis_count = 12;
        o.normals = true;
        o.seed = 3 + storage;
        Asset a;
        REQUIRE(pneuma_test::build(a, o, storage));
        const uint32_t M = pn_baked_basis_count(&a.baked);
        pn_vk_model* model = g.upload(a.baked);
        // 1 NPC, fewer than one invocation's 4, a multiple of 4, not a multiple of 4, many
        for (uint32_t npcs : {1u, 3u, 4u, 5u, 67u})
            for (uint32_t k : {M, 5u}) {
                CAPTURE(storage);
                CAPTURE(npcs);
                CAPTURE(k);
                {  // dense onto rest, into an interleaved 32-byte vertex buffer at offset 4, padded NPC stride
                    Eval e;
                    e.rest = true;
                    e.npcs = npcs;
                    e.k = k;
                    e.out_stride = 32;
                    e.out_offset = 4;
                    e.npc_stride = pn_baked_vertex_count(&a.baked) * 32 + 64;
                    e.weight_stride = M + 3;
                    fill_weights(a.baked, e, npcs);
                    CHECK(max_diff(gpu_eval(g, model, a, e), cpu_eval(a, e)) <= kBound);
                }
                {  // sparse, packed; weights written in the command buffer into device-local memory
                    Eval e;
                    e.output = PN_VK_OUTPUT_SPARSE;
                    e.npcs = npcs;
                    e.k = k;
                    e.device_weights = true;
                    fill_weights(a.baked, e, npcs + 1);
                    uint32_t sets = 0;
                    CHECK(max_diff(gpu_eval(g, model, a, e, &sets), cpu_eval(a, e)) <= kBound);
                    CHECK(sets == 1);  // one descriptor set: one pass, one dispatch for all NPCs
                }
                {  // normal deltas for many NPCs (reference: one pn_evaluate per NPC)
                    Eval e;
                    e.normals = true;
                    e.npcs = npcs;
                    e.k = k;
                    fill_weights(a.baked, e, npcs + 2);
                    CHECK(max_diff(gpu_eval(g, model, a, e), cpu_eval(a, e)) <= kBound);
                }
            }
        pn_vk_model_destroy(model);
    }
    g.close();
}

TEST_CASE("vulkan: bases and outputs bound in chunks under a small storage range give the same result") {
    // The device's offset alignment (4..256 bytes) is kept as slack; a 32-slot block of 7 bases
    // is 2688 B (float) or 1344 B (int16), so with a 4 KiB range each chunk holds 1 (float) or
    // 2..3 (int16, depending on that alignment) of the 8 blocks (250 slots), and one NPC's dense
    // output (300 x 12 B) fills a range on its own.
    const VkDeviceSize range = 4096;
    Gpu g;
    if (!g.open(range)) return;
    CHECK(pn_vk_context_storage_range(g.ctx) == range);
    const uint32_t M = 7;
    for (uint32_t storage : {PN_STORAGE_INT16, PN_STORAGE_FLOAT32})
      for (uint32_t affected : {250u, 33u}) {  // 8 blocks, the last one partial; 2 blocks, 1 slot in the last
        Asset a;
        REQUIRE(random_asset(a, 300, affected, M, storage, 11 + storage + affected));
        pn_vk_model* model = g.upload(a.baked);
        const uint32_t chunks = pn_vk_model_chunk_count(model), blocks = (affected + 31) / 32;
        CAPTURE(storage);
        CAPTURE(affected);
        if (storage == PN_STORAGE_FLOAT32)
            CHECK(chunks == blocks);
        else
            CHECK((chunks == (blocks + 2) / 3 || chunks == (blocks + 1) / 2));
        MESSAGE("storage " << storage << ": " << chunks << " block chunks under a " << range << "-byte range");
        for (uint32_t k : {M, 4u, 2u, 1u, 0u})
            for (uint32_t output : {PN_VK_OUTPUT_DENSE, PN_VK_OUTPUT_SPARSE})
                for (bool normals : {false, true}) {
                    Eval e;
                    e.output = output;
                    e.normals = normals;
                    e.rest = output == PN_VK_OUTPUT_DENSE && !normals;
                    e.npcs = 5;
                    e.k = k;
                    fill_weights(a.baked, e, k);
                    CAPTURE(k);
                    CAPTURE(output);
                    CAPTURE(normals);
                    uint32_t sets = 0;
                    CHECK(max_diff(gpu_eval(g, model, a, e, &sets), cpu_eval(a, e)) <= kBound);
                    // NPCs split too where 5 NPCs' output does not fit one range (33 sparse slots do)
                    if (output == PN_VK_OUTPUT_DENSE || affected == 250)
                        CHECK(sets > chunks);
                    else
                        CHECK(sets == chunks);
                }
        pn_vk_model_destroy(model);
      }
    {  // one NPC's output larger than the range is refused with a clear code
        Asset a;
        REQUIRE(random_asset(a, 1200, 10, 2, PN_STORAGE_FLOAT32, 5));
        pn_vk_model* model = g.upload(a.baked);
        pn_vk_buffer out{};
        REQUIRE(pn_vk_buffer_create(g.ctx, 1200 * 12, 0, PN_VK_MEMORY_DEVICE, &out) == PN_VK_OK);
        pn_vk_batch_desc d{};
        d.model = model;
        d.max_npcs = 1;
        d.out = {out.buffer, 0, out.size};
        d.out_stride = 12;
        pn_vk_batch* b = nullptr;
        CHECK(pn_vk_batch_create(g.ctx, &d, &b) == PN_VK_ERROR_TOO_LARGE);
        d.output = PN_VK_OUTPUT_SPARSE;  // 10 slots fit
        CHECK(pn_vk_batch_create(g.ctx, &d, &b) == PN_VK_OK);
        pn_vk_batch_destroy(b);
        pn_vk_buffer_destroy(g.ctx, &out);
        pn_vk_model_destroy(model);
    }
    g.close();
}

TEST_CASE("vulkan: the golden v1 asset evaluates on the GPU to the recorded deltas") {
    Gpu g;
    if (!g.open()) return;
    pneuma::baker::AlignedBytes bytes;
    REQUIRE(pneuma::baker::read_file(std::string(PNEUMA_TEST_DATA) + "/golden_v1.pnb", bytes));
    Asset a;
    REQUIRE(pn_baked_load(bytes.data(), bytes.size(), &a.baked) == PN_OK);
    std::ifstream in(std::string(PNEUMA_TEST_DATA) + "/golden_v1_expected.txt");
    REQUIRE(in.good());
    const float points[][2] = {{0.f, -1.f}, {0.25f, 0.5f}, {0.8f, 2.f}, {1.f, 3.f}};  // as in tests/test_golden.cpp
    const uint32_t M = pn_baked_basis_count(&a.baked);
    pn_vk_model* model = g.upload(a.baked);
    // All four recorded points as one batch of 4 NPCs.
    Eval e;
    e.output = PN_VK_OUTPUT_SPARSE;
    e.npcs = 4;
    e.k = M;
    e.weights.resize(size_t(4) * M);
    for (int p = 0; p < 4; ++p) REQUIRE(pn_weights(&a.baked, points[p][0], points[p][1], &e.weights[size_t(p) * M], M) == PN_OK);
    const std::vector<float> gpu = gpu_eval(g, model, a, e);
    const size_t A3 = size_t(pn_baked_affected_count(&a.baked)) * 3;
    double worst = 0;
    for (int p = 0; p < 4; ++p) {
        size_t n = 0;
        in >> n;
        REQUIRE(n == A3);
        for (size_t i = 0; i < n; ++i) {
            double x;
            in >> x;
            worst = std::max(worst, std::fabs(x - gpu[p * A3 + i]));
        }
    }
    CHECK(worst <= kBound);
    MESSAGE("golden v1 on the GPU: max |gpu - recorded| = " << worst << " m");
    pn_vk_model_destroy(model);
    g.close();
}

TEST_CASE("vulkan: any valid asset means the same on both paths: float32 planes ignore a stored scale") {
    // The loader accepts any finite scale >= 0; the CPU applies it to int16 planes only. Patch the
    // scales of a float32 asset (and its checksum) and check the GPU does the same.
    Gpu g;
    if (!g.open()) return;
    Asset a;
    REQUIRE(random_asset(a, 300, 120, 5, PN_STORAGE_FLOAT32, 21));
    pn_basis_info* bi = const_cast<pn_basis_info*>(a.baked.basis_info);
    for (uint32_t m = 0; m < 5; ++m) bi[m].scale = bi[m].normal_scale = 3.f + m;
    auto* h = (pn_file_header*)a.bytes.data();
    h->checksum = pn_crc32(0, a.bytes.data() + h->header_size, size_t(h->total_size - h->header_size));
    REQUIRE(pn_baked_load(a.bytes.data(), a.bytes.size(), &a.baked) == PN_OK);
    pn_vk_model* model = g.upload(a.baked);
    for (bool normals : {false, true}) {
        Eval e;
        e.normals = normals;
        e.k = 5;
        fill_weights(a.baked, e, 4);
        CHECK(max_diff(gpu_eval(g, model, a, e), cpu_eval(a, e)) <= kBound);
    }
    pn_vk_model_destroy(model);
    g.close();
}
