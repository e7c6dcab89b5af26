// Counts heap allocations (operator new and malloc family) between start and stop.
#pragma once

#include <atomic>

namespace pneuma_test {
extern std::atomic<bool> g_counting;
extern std::atomic<long> g_allocations;
bool malloc_hooks_active();

struct AllocationScope {
    AllocationScope() {
        g_allocations.store(0);
        g_counting.store(true);
    }
    long stop() {
        g_counting.store(false);
        return g_allocations.load();
    }
    ~AllocationScope() { g_counting.store(false); }
};
}  // namespace pneuma_test
