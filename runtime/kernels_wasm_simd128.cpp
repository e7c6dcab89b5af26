// WebAssembly SIMD128 kernels: 4 lanes, multiply then add. SIMD128 has no fused multiply-add
// (that is in the later relaxed-SIMD proposal), so, like SSE2, these keep the scalar reference's
// rounding and equal it bit for bit. This file alone is built with -msimd128: a module holding
// SIMD128 code only validates on engines with SIMD128 (there is no run-time detection inside a
// module), so the wasm build chooses it at build time (runtime/wasm/CMakeLists.txt).
#include "kernels_impl.h"

#include <wasm_simd128.h>

namespace pneuma::detail {
namespace {
struct WasmSimd128Ops {
    using V = v128_t;
    static constexpr uint32_t W = 4;
    static V zero() { return wasm_f32x4_splat(0.f); }
    static V set1(float x) { return wasm_f32x4_splat(x); }
    static V load_f32(const float* p) { return wasm_v128_load(p); }
    // int16 -> float without f32x4.convert: clang 14 folds sext + convert into a convert of <4 x i16>,
    // which the wasm backend scalarises into 4 extract_lane + f32.convert + replace_lane (the
    // kernel then ran slower than scalar). The bits of 1.5 * 2^23 plus a sign-extended integer i
    // (|i| < 2^22) are the float 1.5 * 2^23 + i, so one integer add and one float subtract give
    // float(i) exactly, and stay two vector instructions.
    static V load_i16(const int16_t* p) {
        const V i = wasm_i32x4_load16x4(p);
        return wasm_f32x4_sub(wasm_i32x4_add(i, wasm_i32x4_const_splat(0x4B400000)), wasm_f32x4_const_splat(12582912.f));
    }
    static V madd(V a, V b, V c) { return wasm_f32x4_add(wasm_f32x4_mul(a, b), c); }
    static void store(float* p, V v) { wasm_v128_store(p, v); }
    // x = [x0..x3], y, z -> [x0 y0 z0 x1] [y1 z1 x2 y2] [z2 x3 y3 z3]; shuffle lanes 0-3 pick from
    // the first operand, 4-7 from the second.
    static void store3(float* o, const float* px, const float* py, const float* pz, const float* r) {
        const V x = wasm_v128_load(px), y = wasm_v128_load(py), z = wasm_v128_load(pz);
        const V xy = wasm_i32x4_shuffle(x, y, 0, 4, 1, 5);   // x0 y0 x1 y1
        const V yz = wasm_i32x4_shuffle(y, z, 1, 5, 2, 6);   // y1 z1 y2 z2
        const V xy3 = wasm_i32x4_shuffle(x, y, 3, 7, 3, 7);  // x3 y3 x3 y3
        V o0 = wasm_i32x4_shuffle(xy, z, 0, 1, 4, 2);        // x0 y0 z0 x1
        V o1 = wasm_i32x4_shuffle(yz, x, 0, 1, 6, 2);        // y1 z1 x2 y2
        V o2 = wasm_i32x4_shuffle(z, xy3, 2, 4, 5, 3);       // z2 x3 y3 z3
        if (r) {
            o0 = wasm_f32x4_add(o0, wasm_v128_load(r));
            o1 = wasm_f32x4_add(o1, wasm_v128_load(r + 4));
            o2 = wasm_f32x4_add(o2, wasm_v128_load(r + 8));
        }
        wasm_v128_store(o, o0);
        wasm_v128_store(o + 4, o1);
        wasm_v128_store(o + 8, o2);
    }
};
}  // namespace
const Kernels kWasmSimd128Kernels = KernelSet<WasmSimd128Ops>::make(PN_ISA_WASM_SIMD128);
}  // namespace pneuma::detail
