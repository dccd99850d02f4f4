#include "cache_model.h"

#include <stdexcept>

namespace stochz {

CacheModel::CacheModel(uint64_t size_bytes, uint32_t line_bytes, uint32_t ways, bool xor_index)
    : line_bytes_(line_bytes), xor_index_(xor_index) {
    if (line_bytes == 0 || size_bytes < line_bytes) throw std::invalid_argument("cache smaller than a line");
    uint64_t lines = size_bytes / line_bytes;
    if (ways == 0 || ways > lines) ways = uint32_t(lines);
    if (lines % ways) throw std::invalid_argument("cache lines not a multiple of the ways");
    ways_ = ways;
    sets_ = uint32_t(lines / ways);
    lines_.resize(lines);
    data_.resize(lines * line_bytes);
}

bool CacheModel::lookup(uint64_t addr, Slot& slot) {
    uint64_t tag = line_addr(addr);
    uint32_t set = set_of(addr);
    for (uint32_t w = 0; w < ways_; ++w) {
        Line& l = lines_[uint64_t(set) * ways_ + w];
        if (l.valid && l.tag == tag) {
            l.stamp = ++clock_;
            slot = {set, w};
            return true;
        }
    }
    return false;
}

bool CacheModel::find(uint64_t addr, Slot& slot) const {
    uint64_t tag = line_addr(addr);
    uint32_t set = set_of(addr);
    for (uint32_t w = 0; w < ways_; ++w) {
        const Line& l = lines_[uint64_t(set) * ways_ + w];
        if (l.valid && l.tag == tag) {
            slot = {set, w};
            return true;
        }
    }
    return false;
}

CacheModel::Slot CacheModel::victim_slot(uint64_t addr, Victim& v) const {
    uint32_t set = set_of(addr);
    uint32_t best = 0;
    uint64_t best_stamp = UINT64_MAX;
    for (uint32_t w = 0; w < ways_; ++w) {
        const Line& l = lines_[uint64_t(set) * ways_ + w];
        if (!l.valid) { best = w; best_stamp = 0; break; }
        if (l.stamp < best_stamp) { best = w; best_stamp = l.stamp; }
    }
    const Line& l = lines_[uint64_t(set) * ways_ + best];
    v.valid = l.valid;
    v.dirty = l.valid && l.dirty;
    v.addr = l.tag;
    return {set, best};
}

void CacheModel::fill(const Slot& s, uint64_t addr, bool dirty) {
    Line& l = line(s);
    l.tag = line_addr(addr);
    l.valid = true;
    l.dirty = dirty;
    l.stamp = ++clock_;
}

}  // namespace stochz
