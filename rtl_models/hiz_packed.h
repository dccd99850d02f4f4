// PACKED ZMASK tile (Paper IV §4.1, §5): a two-layer ZMASK entry of 128
// samples packed into 128 bits for memory. In the HiZ cache a tile is the
// plain 224-bit entry (zmin + 2 zmax at 32 bits, 128-bit selection mask, 28 B;
// four tiles = one 112 B cache line); on eviction the line of four tiles is
// packed to one 64 B memory line:
//   bits   0..14  single   (Less: zmin, rounded down / Greater: zmax, up)
//   bits  15..29  layer[0] (Less: zmax0, up       / Greater: zmin0, down)
//   bits  30..44  layer[1]
//   bit   45      direction (0 Less, 1 Greater)
//   bits  46..127 selection mask, block-compressed (82 bits)
// Values are the 4e11m codes of hiz_zmask.h (pack_key_*). The mask is split
// into 16 blocks of 8 samples (block k = samples 8k..8k+7); the first 16 mask
// bits say which blocks are mixed, then per block in order: uniform -> 1 bit
// (its layer), mixed -> 8 bits (bit i = layer of sample 8k+i). Cost
// c = 2*16 + 7*m bits for m mixed blocks, so m <= 7 fits in 82 bits. With
// more mixed blocks the cheapest ones (fewest samples in the nearer layer) are
// forced whole to the farther layer (Less: larger zmax; Greater: smaller zmin)
// until 7 remain: lossy but conservative (a sample's bound only loosens).
// docs/HIZ_ZMASK.md draws the layout.
#pragma once
#include <cstdint>

#include "hiz_zmask.h"

namespace stochz {

constexpr int kPackedSamples = 128;      // samples a PACKED ZMASK tile
constexpr int kPackedTileBytes = 16;     // in memory
constexpr int kPackedCacheTileBytes = 28;  // in the HiZ cache (224 b)
constexpr int kPackedTilesPerLine = 4;   // 4 x 16 B = 64 B memory line; 4 x 28 B = 112 B cache line
constexpr int kPackedBlockSamples = 8;   // b
constexpr int kPackedBlocks = kPackedSamples / kPackedBlockSamples;
constexpr int kPackedMaskBits = 82;
constexpr int kPackedMaxMixedBlocks = (kPackedMaskBits - 2 * kPackedBlocks) / (kPackedBlockSamples - 1);  // 7

// Compressed size in bits of a two-layer selection mask (sel0 of 128 samples).
int packed_mask_cost(const ZMaskSamples& sel0);
int packed_mixed_blocks(const ZMaskSamples& sel0);

// Force mixed blocks to the farther layer until at most kPackedMaxMixedBlocks
// remain. Returns how many blocks were forced (0: the mask fits as it is).
int packed_force_mask(ZMaskEntry& e);

// Pack a 128-sample two-layer entry (keys in format f) into 16 bytes;
// conservative: the decoded entry bounds every sample the input bounds.
// Returns the number of mask blocks forced (0 = mask lossless).
int packed_encode(DepthFormat f, const ZMaskEntry& e, uint8_t out[kPackedTileBytes]);
ZMaskEntry packed_decode(DepthFormat f, const uint8_t in[kPackedTileBytes]);

}  // namespace stochz
