// Kernel selection: detect the CPU once at start-up, then a pointer read per call.
#include "internal.h"

#include <atomic>
#include <initializer_list>

namespace pneuma::detail {
namespace {

const Kernels* kernels_for(pn_isa isa) {
    switch (isa) {
        case PN_ISA_SCALAR: return &kScalarKernels;
#if defined(PNEUMA_HAVE_SSE2)
        case PN_ISA_SSE2: return &kSse2Kernels;
#endif
#if defined(PNEUMA_HAVE_AVX2)
        case PN_ISA_AVX2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? &kAvx2Kernels : nullptr;
#endif
#if defined(PNEUMA_HAVE_AVX512)
        // libgcc's cpuinfo reports AVX-512 only when the OS saves the zmm and mask state (XCR0).
        case PN_ISA_AVX512:
            return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                           __builtin_cpu_supports("avx512vl")
                       ? &kAvx512Kernels
                       : nullptr;
#endif
#if defined(PNEUMA_HAVE_NEON)
        case PN_ISA_NEON: return &kNeonKernels;
#endif
#if defined(PNEUMA_HAVE_WASM_SIMD128)
        case PN_ISA_WASM_SIMD128: return &kWasmSimd128Kernels;  // a module with it only runs where SIMD128 does
#endif
        default: return nullptr;
    }
}

const Kernels* detect() {
#if defined(PNEUMA_HAVE_AVX2)
    __builtin_cpu_init();  // may run before the constructors that normally do this
#endif
    for (pn_isa isa : {PN_ISA_AVX512, PN_ISA_AVX2, PN_ISA_NEON, PN_ISA_WASM_SIMD128, PN_ISA_SSE2})
        if (const Kernels* k = kernels_for(isa)) return k;
    return &kScalarKernels;
}

// Constant-initialized to null, detected on first use. No lock: threads that race on the first
// call each detect and store the same pointer. Relaxed atomic so pn_set_isa is race-free.
std::atomic<const Kernels*> g_kernels{nullptr};

}  // namespace

const Kernels& active_kernels() {
    const Kernels* k = g_kernels.load(std::memory_order_relaxed);
    if (!k) {
        k = detect();
        g_kernels.store(k, std::memory_order_relaxed);
    }
    return *k;
}

}  // namespace pneuma::detail

using namespace pneuma::detail;

extern "C" {

pn_isa pn_active_isa(void) { return active_kernels().isa; }

int pn_isa_supported(pn_isa isa) { return kernels_for(isa) != nullptr; }

pn_result pn_set_isa(pn_isa isa) {
    const Kernels* k = isa == PN_ISA_AUTO ? detect() : kernels_for(isa);
    if (!k) return PN_ERROR_INVALID_ARGUMENT;
    g_kernels.store(k, std::memory_order_relaxed);
    return PN_OK;
}

const char* pn_isa_name(pn_isa isa) {
    switch (isa) {
        case PN_ISA_SCALAR: return "scalar";
        case PN_ISA_SSE2: return "sse2";
        case PN_ISA_AVX2: return "avx2+fma";
        case PN_ISA_NEON: return "neon";
        case PN_ISA_AVX512: return "avx512";
        case PN_ISA_WASM_SIMD128: return "wasm_simd128";
        case PN_ISA_AUTO: return "auto";
    }
    return "unknown";
}

}  // extern "C"
