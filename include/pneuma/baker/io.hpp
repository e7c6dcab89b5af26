// File I/O for the offline tools: aligned reads and crash-safe writes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

// Bytes with 16-byte aligned storage, as the runtime loaders require.
class AlignedBytes {
public:
    AlignedBytes() = default;
    explicit AlignedBytes(size_t size);
    AlignedBytes(const void* data, size_t size);
    uint8_t* data() { return data_.get(); }
    const uint8_t* data() const { return data_.get(); }
    size_t size() const { return size_; }
    std::span<const uint8_t> span() const { return {data(), size_}; }

private:
    struct Free {
        void operator()(uint8_t* p) const;
    };
    std::unique_ptr<uint8_t[], Free> data_;
    size_t size_ = 0;
};

// Reads a whole file. Refuses files above max_size bytes with a message naming the file.
Status read_file(const std::string& path, AlignedBytes& out, uint64_t max_size = uint64_t(1) << 32);

// Writes bytes to `path` crash-safely: a temporary file in the same directory, flushed and
// fsync'ed, then renamed over the target. A failed or killed run leaves the old file intact.
Status write_file_atomic(const std::string& path, std::span<const uint8_t> bytes);
inline Status write_file_atomic(const std::string& path, const std::string& text) {
    return write_file_atomic(path, std::span<const uint8_t>((const uint8_t*)text.data(), text.size()));
}

}  // namespace pneuma::baker
