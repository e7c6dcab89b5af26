// Builds a Pneuma container (header, section table, 16-byte aligned sections, CRC-32) in
// memory. Every writer of .pnb, .pnml and .pnc goes through this one class.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "pneuma/format.h"

namespace pneuma::baker {

class ContainerWriter {
public:
    // Adds a section; kinds must be unique. Bytes are copied.
    void add(uint32_t kind, std::span<const uint8_t> bytes, uint32_t section_version = 1);
    template <class T>
    void add_pod(uint32_t kind, const std::vector<T>& values, uint32_t section_version = 1) {
        add(kind, std::span<const uint8_t>((const uint8_t*)values.data(), values.size() * sizeof(T)), section_version);
    }
    // Lays out and checksums the file.
    std::vector<uint8_t> finish(uint32_t magic, uint32_t version) const;

private:
    struct Section {
        uint32_t kind;
        uint32_t version;
        std::vector<uint8_t> bytes;
    };
    std::vector<Section> sections_;
};

// Appends the bytes of a trivially copyable value to a byte vector.
template <class T>
void append_pod(std::vector<uint8_t>& out, const T& value) {
    const size_t at = out.size();
    out.resize(at + sizeof(T));
    std::memcpy(out.data() + at, &value, sizeof(T));
}
template <class T>
void append_pod(std::vector<uint8_t>& out, const T* values, size_t count) {
    const size_t at = out.size();
    out.resize(at + sizeof(T) * count);
    if (count) std::memcpy(out.data() + at, values, sizeof(T) * count);
}

}  // namespace pneuma::baker
