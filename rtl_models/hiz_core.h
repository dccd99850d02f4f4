// HiZ coarse test and forward update on one tile's coarse entry (Paper IV §2).
//
// A coarse entry bounds every stored sample of its tile: zmin <= key <= zmax,
// in order keys (depth_format.h). The coarse test compares the triangle's
// conservative [zmin, zmax] over its covered samples with the tile's bounds:
//   Cull      no covered sample can pass the depth test,
//   Pass      every covered sample passes (written without a per-sample test),
//   Ambiguous the depth test decides per sample.
// The forward update keeps the bound conservative using only what the
// rasterizer knows: zmin (less-than) may always move; zmax only when the
// triangle covers the whole tile. Feedback of exact zmax from the depth unit
// is the later HiZ family's job (FeedbackMessage carries it).
#pragma once
#include <cstdint>

#include "render_state.h"

namespace stochz {

struct CoarseEntry {
    uint32_t zmin_key, zmax_key;
};

enum class CoarseDecision : uint8_t { Ambiguous = 0, Pass = 1, Cull = 2 };

const char* decision_name(CoarseDecision d);

CoarseDecision coarse_test(CompareFunc f, const CoarseEntry& tile, uint32_t tri_zmin,
                           uint32_t tri_zmax);

// Forward update after a tile that was not culled. full = every sample of
// the tile is covered by the triangle.
void forward_update(CompareFunc f, bool depth_write, CoarseEntry& tile, uint32_t tri_zmin,
                    uint32_t tri_zmax, bool full);

// Feedback from the depth unit: exact bounds of a tile's stored samples at
// some moment. Applying it tightens the entry (intersection keeps it
// conservative only if no later write happened in between; the HiZ family
// handles ordering).
struct FeedbackMessage {
    uint32_t tile_index;
    uint32_t zmin_key, zmax_key;
    uint32_t triangle_id;  // the tile's state after this triangle's depth test
};

}  // namespace stochz
