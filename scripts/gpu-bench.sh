#!/usr/bin/env bash
# Builds pneuma_bench_vulkan and runs it on this machine's Vulkan GPU, then prints a table.
#
#   scripts/gpu-bench.sh [extra Google Benchmark flags, e.g. --benchmark_filter=Throughput]
#
# Environment: BUILD_DIR (default build-gpu-bench), MIN_TIME (default 0.2 s per benchmark),
# JOBS (default nproc), PNEUMA_VK_DEVICE=index to pick a device (default: first discrete GPU).
# Needs cmake, ninja, g++, libvulkan-dev, glslc, spirv-tools, libvulkan-volk-dev,
# libbenchmark-dev and nlohmann-json3-dev (scripts/install-deps.sh installs them) and a Vulkan driver
# (NVIDIA: the driver's nvidia_icd.json under /usr/share/vulkan/icd.d or /etc/vulkan/icd.d).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${BUILD_DIR:-$root/build-gpu-bench}
min_time=${MIN_TIME:-0.2}
jobs=${JOBS:-$(nproc)}

# The real driver, not the lavapipe pin the test suite uses.
unset VK_ICD_FILENAMES VK_DRIVER_FILES VK_INSTANCE_LAYERS

cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPNEUMA_BUILD_VULKAN=ON \
  -DPNEUMA_BUILD_BENCH=ON -DPNEUMA_BUILD_BAKER=OFF -DPNEUMA_BUILD_TESTS=OFF -DPNEUMA_BUILD_SAMPLES=OFF >/dev/null
ninja -C "$build" -j "$jobs" pneuma_bench_vulkan

if command -v vulkaninfo >/dev/null 2>&1; then
  echo "== Vulkan devices"
  vulkaninfo --summary 2>/dev/null | grep -E "deviceName|deviceType|driverInfo" || true
fi
json="$build/gpu-bench.json"
echo "== pneuma_bench_vulkan (min time ${min_time}s)"
"$build/bench/pneuma_bench_vulkan" --benchmark_min_time="$min_time" --benchmark_out="$json" \
  --benchmark_out_format=json "$@"

python3 - "$json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
ctx = d["context"]
dev = ctx.get("vulkan_device", "?")
print()
print(f"Device: {dev}; host: {ctx.get('num_cpus')} CPUs at {ctx.get('mhz_per_cpu')} MHz")
if "llvmpipe" in dev.lower() or "lavapipe" in dev.lower():
    print("warning: this is Mesa's CPU implementation, not a GPU (is the GPU driver's ICD installed?)")
print()
print("| benchmark | time (us) | M items/s | GB/s written | wall (us) | GPU (us) |")
print("|---|---:|---:|---:|---:|---:|")
for b in d["benchmarks"]:
    if b.get("run_type") == "aggregate" or b.get("error_occurred"):
        continue
    scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[b.get("time_unit", "ns")]
    t = b["real_time"] * scale
    items = b.get("items_per_second")
    gbs = b.get("bytes_per_second")
    f = lambda x, fmt: (fmt % x) if x is not None else ""
    print(f"| {b['name']} | {t:.2f} | {f(items and items / 1e6, '%.1f')} | {f(gbs and gbs / 1e9, '%.2f')} "
          f"| {f(b.get('wall_us'), '%.1f')} | {f(b.get('gpu_us'), '%.1f')} |")
print()
print("BM_VkThroughput time = GPU time between timestamps (manual time); wall = submit + wait.")
print("BM_CpuBatch runs the same crowd on this machine's CPU (one thread, active ISA) for comparison.")
PY
