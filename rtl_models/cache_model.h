// Set-associative write-back cache with true LRU replacement: tags, state and
// the line data itself (the data really lives here while a line is cached).
// Used by the depth cache, the HiZ cache and the tile-table cache.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace stochz {

class CacheModel {
public:
    // size_bytes / line_bytes lines, `ways` per set (ways = 0: fully associative).
    // xor_index: the set is the line address XOR-folded with its upper bits
    // instead of the line address modulo the sets, so lines that recur at a
    // fixed stride (the first lines of compressed tiles) spread over all sets.
    CacheModel(uint64_t size_bytes, uint32_t line_bytes, uint32_t ways, bool xor_index = false);

    struct Slot { uint32_t set, way; };
    struct Victim { bool valid = false, dirty = false; uint64_t addr = 0; };

    uint32_t line_bytes() const { return line_bytes_; }
    uint32_t sets() const { return sets_; }
    uint32_t ways() const { return ways_; }
    uint64_t line_addr(uint64_t addr) const { return addr - addr % line_bytes_; }

    // Finds the line holding addr; true on a hit (and marks it most recent).
    bool lookup(uint64_t addr, Slot& slot);
    // The same without touching the replacement state (debug access).
    bool find(uint64_t addr, Slot& slot) const;
    size_t slot_index(const Slot& s) const { return size_t(s.set) * ways_ + s.way; }
    // The slot a miss on addr will fill (LRU way of its set) and what it holds.
    Slot victim_slot(uint64_t addr, Victim& victim) const;
    // Installs addr's line in slot (after the caller wrote back the victim).
    void fill(const Slot& slot, uint64_t addr, bool dirty);

    uint8_t* data(const Slot& s) { return &data_[(uint64_t(s.set) * ways_ + s.way) * line_bytes_]; }
    void mark_dirty(const Slot& s) { line(s).dirty = true; }
    bool is_dirty(const Slot& s) const { return line(s).dirty; }
    uint64_t addr_of(const Slot& s) const { return line(s).tag; }
    bool is_valid(const Slot& s) const { return line(s).valid; }
    void invalidate(const Slot& s) { line(s).valid = false; line(s).dirty = false; }
    void invalidate_all() {
        for (Line& l : lines_) l.valid = l.dirty = false;
    }

    // Every valid dirty line, for a flush; clears their dirty bits.
    template <class F> void for_each_dirty(F&& f) {
        for (uint32_t set = 0; set < sets_; ++set)
            for (uint32_t way = 0; way < ways_; ++way) {
                Slot s{set, way};
                Line& l = line(s);
                if (l.valid && l.dirty) { f(l.tag, data(s)); l.dirty = false; }
            }
    }

private:
    struct Line { uint64_t tag = 0; uint64_t stamp = 0; bool valid = false, dirty = false; };
    Line& line(const Slot& s) { return lines_[uint64_t(s.set) * ways_ + s.way]; }
    const Line& line(const Slot& s) const { return lines_[uint64_t(s.set) * ways_ + s.way]; }
    uint32_t set_of(uint64_t addr) const {
        const uint64_t a = addr / line_bytes_;
        if (!xor_index_) return uint32_t(a % sets_);
        const uint64_t s = sets_;
        return uint32_t((a ^ (a / s) ^ (a / (s * s))) % s);
    }

    uint32_t line_bytes_, sets_, ways_;
    bool xor_index_ = false;
    uint64_t clock_ = 0;
    std::vector<Line> lines_;
    std::vector<uint8_t> data_;
};

}  // namespace stochz
