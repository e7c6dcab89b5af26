// Container layout: header, section table, then each section at the next 16-byte boundary.
#include "pneuma/baker/container_writer.hpp"

#include <stdexcept>

#include "pneuma/pneuma.h"

namespace pneuma::baker {

void ContainerWriter::add(uint32_t kind, std::span<const uint8_t> bytes, uint32_t section_version) {
    for (const Section& s : sections_)
        if (s.kind == kind) throw std::logic_error("ContainerWriter: duplicate section kind");
    sections_.push_back(Section{kind, section_version, std::vector<uint8_t>(bytes.begin(), bytes.end())});
}

std::vector<uint8_t> ContainerWriter::finish(uint32_t magic, uint32_t version) const {
    if (sections_.size() > PN_MAX_SECTIONS) throw std::logic_error("ContainerWriter: too many sections");
    auto align = [](uint64_t x) { return (x + PN_CONTAINER_ALIGNMENT - 1) / PN_CONTAINER_ALIGNMENT * PN_CONTAINER_ALIGNMENT; };
    uint64_t at = align(PN_HEADER_SIZE + sections_.size() * PN_SECTION_ENTRY_SIZE);
    std::vector<pn_section_entry> table;
    for (const Section& s : sections_) {
        table.push_back(pn_section_entry{s.kind, s.version, at, s.bytes.size(), 0});
        at = align(at + s.bytes.size());
    }
    std::vector<uint8_t> out(at, 0);
    std::memcpy(out.data() + PN_HEADER_SIZE, table.data(), table.size() * sizeof(pn_section_entry));
    for (size_t i = 0; i < sections_.size(); ++i)
        if (!sections_[i].bytes.empty())
            std::memcpy(out.data() + table[i].offset, sections_[i].bytes.data(), sections_[i].bytes.size());
    pn_file_header h{};
    h.magic = magic;
    h.version = version;
    h.total_size = out.size();
    h.header_size = PN_HEADER_SIZE;
    h.section_count = (uint32_t)sections_.size();
    h.checksum = pn_crc32(0, out.data() + PN_HEADER_SIZE, out.size() - PN_HEADER_SIZE);
    std::memcpy(out.data(), &h, sizeof(h));
    return out;
}

}  // namespace pneuma::baker
