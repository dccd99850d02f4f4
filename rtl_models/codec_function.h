// Function codecs (Paper I §3.1 plane encoding, Paper III generalized plane
// encoding): a compressed tile is a table of the rasterizer's exact depth
// functions, their fp32 coefficients stored as raw IEEE bits, and a per-sample
// index into that table. Decoding evaluates each sample's function with
// StoredFunction::word_at, the same fp32 arithmetic the rasterizer used, so the
// round trip is lossless by construction. Bit layouts and mode tables:
// docs/CODECS_FUNCTION.md.
//
// Both codecs use the tile-table mode as the line count (mode m = m lines,
// m < ctx.raw_lines()); what a mode holds follows from the bit budget of its
// lines, the tile size ctx.n and the functions' coefficient counts.
//
// compress() contract: in.fns->index[i] names the function that produced
// in.words[i] (word == fns[index[i]].word_at(site i)), or kClearIndex for a
// cleared sample (word == clear_word). Functions no sample uses are deleted
// and the index renumbered in place (Paper I: the compressor works with one
// function more than the format holds, the depth unit appends the new
// triangle's before compressing), whether or not the tile then fits.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "codec.h"

namespace stochz {

// Field widths shared by both layouts.
constexpr uint32_t kCoefBits = 32;      // fp32 coefficient, raw IEEE bits
constexpr uint32_t kRefPointBits = 23;  // static plane xr * 256 (or yr): [0, 16384] on the 1/256 grid
constexpr uint32_t kOriginBits = 11;    // descriptor origin / 8: re-based on the 8x8 pixel grid, < 16384
constexpr uint32_t kExpansionTBits = 5; // local descriptors: t0 * 32, 0..31
constexpr uint32_t kExpansionLensBits = 5;  // local descriptors: u0 * 8 + 8 (and v0), 0..16
constexpr uint32_t kKindBits = 3;       // DepthFunctionKind (0..5; 6, 7 malformed)
constexpr uint32_t kGpeCountBits = 5;   // functions in a GPE tile, 0..31
constexpr uint32_t kGpeHeaderBits = kGpeCountBits + 1;  // + the clear flag c (Paper III Table 3)
constexpr uint32_t kMaxTileFunctions = 31;  // 5 index bits with one code kept for "cleared"

// ceil(log2(v)), 0 for v <= 1: index bits for v codes.
uint32_t index_bits(uint32_t v);

// --- Plane encoding (Paper I §3.1) ---------------------------------------
// A plane slot: A, B, C (3 x 32) then xr, yr (2 x 23) = 142 bits.
constexpr uint32_t kPlaneBits = 3 * kCoefBits + 2 * kRefPointBits;
// Planes mode `lines` holds for an n-sample tile: the largest P with
// P * 142 + n * index_bits(P + 1) <= lines * 512, capped at max_planes
// (CodecOptions::pe_max_planes) and kMaxTileFunctions.
uint32_t pe_capacity(uint32_t n, uint32_t lines, uint32_t max_planes);
// Highest PE mode (= line count) for a tile of raw_lines lines.
uint32_t pe_max_lines(uint32_t raw_lines);

// --- GPE (Paper III) -------------------------------------------------------
// Bits one function takes in the GPE table: kind, then (non-static) an
// origin flag and, if set, the origin; then its coefficients (static: A, B,
// C, xr, yr as in PE). local: the frame's descriptors are expanded per block
// (DescriptorOrigin::Local): every non-static function has its expansion
// point instead of the flag: origin, t0 for moving kinds, u0 and v0 for lens kinds.
uint32_t gpe_function_bits(DepthFunctionKind k, bool origin, bool local = false);
// Line counts GPE compresses to: Paper III's 1, 2, 3, 4, 8, below raw_lines.
bool gpe_valid_lines(uint32_t lines, uint32_t raw_lines);
// Functions of one kind a GPE mode holds (the rows of Paper III Tables 3 and 4
// in our bit counts): the largest F with header + F * bits + n * index_bits(F + c)
// <= lines * 512 (0 if none).
uint32_t gpe_capacity(uint32_t n, uint32_t lines, DepthFunctionKind k, bool clear, bool origin = false,
                      bool local = false);

class PlaneCodec : public TileCodec {
public:
    explicit PlaneCodec(uint32_t max_planes = 4);
    const char* name() const override { return "plane"; }
    bool needs_functions() const override { return true; }
    const char* mode_name(uint8_t mode) const override;  // "pe1x2": 1 line, 2 planes
    CompressResult compress(const TileContext& ctx, TileSamples& in, uint8_t* out) override;
    bool decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                    TileSamples& out) override;

private:
    void name_modes(uint32_t n);
    uint32_t max_planes_;
    uint32_t named_n_ = 0;
    std::string names_[16];
};

class GpeCodec : public TileCodec {
public:
    const char* name() const override { return "gpe"; }
    bool needs_functions() const override { return true; }
    const char* mode_name(uint8_t mode) const override;  // "gpe2": 2 lines
    CompressResult compress(const TileContext& ctx, TileSamples& in, uint8_t* out) override;
    bool decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                    TileSamples& out) override;
};

}  // namespace stochz
