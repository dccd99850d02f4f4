#include "sample_table.h"

#include <algorithm>
#include <cstring>

namespace stochz {

size_t SampleTables::bytes_per_tile(const TileGeometry& geo) {
    return size_t(geo.samples_per_tile()) * (5 * sizeof(float) + 2 * sizeof(uint16_t)) + sizeof(TileSampleTable);
}

SampleTables::SampleTables(const SamplePattern& pat, const TileGeometry& geo, size_t budget_bytes)
    : pat_(pat), geo_(geo) {
    const size_t per = bytes_per_tile(geo);
    size_t want = std::max<size_t>(16, budget_bytes / std::max<size_t>(per, 1));
    // Never more slots than tiles; a power of two so the slot is a mask of the index.
    want = std::min(want, size_t(std::max(1, geo.tile_count())));
    size_t slots = 1;
    while (slots < want) slots <<= 1;
    slots_.resize(slots);
    mask_ = uint32_t(slots - 1);
}

size_t SampleTables::resident_bytes() const {
    size_t b = slots_.size() * sizeof(TileSampleTable);
    for (const TileSampleTable& s : slots_) b += s.capacity;
    return b;
}

void SampleTables::build(TileSampleTable& e, int tx, int ty, int g, int key) {
    const int slots = geo_.n();
    const int n = geo_.samples_per_tile();
    const size_t need = size_t(n) * (5 * sizeof(float) + 2 * sizeof(uint16_t));
    if (e.capacity < need) {
        e.storage.reset(new unsigned char[need]);
        e.capacity = need;
    }
    unsigned char* p = e.storage.get();
    e.x = reinterpret_cast<float*>(p);
    e.y = e.x + n;
    e.t = e.y + n;
    e.u = e.t + n;
    e.v = e.u + n;
    e.idx = reinterpret_cast<uint16_t*>(e.v + n);
    e.pos = e.idx + n;
    e.n = n;
    e.key = key;
    ++builds_;
    // Unsorted values in mask order first (in pos/idx scratch: cells), then a counting sort.
    thread_local std::vector<SampleTUV> q;
    thread_local std::vector<uint16_t> cell;
    q.resize(size_t(n));
    cell.resize(size_t(n));
    uint32_t count[TileSampleTable::kTimeCells + 1] = {};
    const int px0 = tx * geo_.tile_w, py0 = ty * geo_.tile_h;
    int k = 0;
    for (int ly = 0; ly < geo_.tile_h; ++ly)
        for (int lx = 0; lx < geo_.tile_w; ++lx)
            for (int slot = 0; slot < slots; ++slot, ++k) {
                const int i = geo_.member(g, slot);
                q[size_t(k)] = pat_.tuv(px0 + lx, py0 + ly, i);
                cell[size_t(k)] = uint16_t(TileSampleTable::time_cell(q[size_t(k)].t));
                ++count[cell[size_t(k)] + 1];
            }
    for (int c = 0; c < TileSampleTable::kTimeCells; ++c) count[c + 1] += count[c];
    for (int c = 0; c <= TileSampleTable::kTimeCells; ++c) e.start[c] = uint16_t(count[c]);
    k = 0;
    for (int ly = 0; ly < geo_.tile_h; ++ly)
        for (int lx = 0; lx < geo_.tile_w; ++lx)
            for (int slot = 0; slot < slots; ++slot, ++k) {
                const int i = geo_.member(g, slot);
                const uint32_t at = count[cell[size_t(k)]]++;
                e.x[at] = float(lx) + float(pat_.sub_x(i)) * (1.0f / kSubpixelScale);
                e.y[at] = float(ly) + float(pat_.sub_y(i)) * (1.0f / kSubpixelScale);
                e.t[at] = q[size_t(k)].t;
                e.u[at] = q[size_t(k)].u;
                e.v[at] = q[size_t(k)].v;
                e.idx[at] = uint16_t(k);
                e.pos[k] = uint16_t(at);
            }
}

const TileSampleTable& SampleTables::tile(int tx, int ty, int g) {
    const int key = geo_.tile_index(tx, ty, g);
    TileSampleTable& e = slots_[size_t(uint32_t(key) & mask_)];
    ++lookups_;
    if (e.key != key) build(e, tx, ty, g, key);
    return e;
}

SampleTUV SampleTables::tuv(int px, int py, int i) {
    const int tx = px / geo_.tile_w, ty = py / geo_.tile_h, g = geo_.group_of(i);
    const TileSampleTable& e = tile(tx, ty, g);
    const int k = ((py - ty * geo_.tile_h) * geo_.tile_w + (px - tx * geo_.tile_w)) * geo_.n() + geo_.slot_of(i);
    const int at = e.pos[k];
    return SampleTUV{e.t[at], e.u[at], e.v[at]};
}

}  // namespace stochz
