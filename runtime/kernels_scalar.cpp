// Scalar reference kernels. Built with auto-vectorization disabled (see runtime/CMakeLists.txt)
// so that this really is the one-lane reference every SIMD path is tested against.
#include "kernels_impl.h"

namespace pneuma::detail {
namespace {
struct ScalarOps {
    using V = float;
    static constexpr uint32_t W = 1;
    static V zero() { return 0.f; }
    static V set1(float x) { return x; }
    static V load_f32(const float* p) { return *p; }
    static V load_i16(const int16_t* p) { return (float)*p; }
    static V madd(V a, V b, V c) { return a * b + c; }
    static void store(float* p, V v) { *p = v; }
    static void store3(float* o, const float* x, const float* y, const float* z, const float* r) {
        o[0] = *x + (r ? r[0] : 0.f);
        o[1] = *y + (r ? r[1] : 0.f);
        o[2] = *z + (r ? r[2] : 0.f);
    }
};
}  // namespace
const Kernels kScalarKernels = KernelSet<ScalarOps>::make(PN_ISA_SCALAR);
}  // namespace pneuma::detail
