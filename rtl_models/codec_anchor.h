// Anchor encoding (Hasselgren & Akenine-Moller's survey, as the thesis §3.2
// summarises it): planes derived from the depth data itself -- each an anchor
// sample plus two deltas to neighbouring samples -- and per-sample residuals
// that correct the (inexact) prediction, with a selector bit per sample when
// a second plane is used. Lossless; exact integer arithmetic on order keys.
//
// Tile-table mode = number of lines L (1 .. min(raw_lines-1, 15)); the plane
// count is the first bit of the tile. Layout: docs/CODECS_SAMPLE.md.
#pragma once
#include <vector>

#include "codec.h"

namespace stochz {

class AnchorCodec : public TileCodec {
public:
    static constexpr int kSlopeFrac = 16;  // deltas: key per 1/256 pixel, Q15.16 (= key per pixel, Q23.8)

    const char* name() const override { return "anchor"; }
    // "anchor<k>" (k residual bits of the one-plane layout at that line count).
    const char* mode_name(uint8_t mode) const override;
    CompressResult compress(const TileContext& ctx, TileSamples& in, uint8_t* out) override;
    bool decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                    TileSamples& out) override;

    // Bits of one plane: anchor index (ceil(log2 S)), anchor key 32, dx 32, dy 32.
    static uint32_t plane_bits(uint32_t samples);
    // Residual bits k of an L-line tile with `planes` planes, -1 if none fit:
    //   k = floor((512 L - 1 - planes plane_bits - (planes - 1) S) / S), at most 32.
    static int residual_bits(uint32_t samples, uint32_t lines, uint32_t planes);
    static uint32_t max_mode(const TileContext& ctx);

    struct Plane {
        uint32_t anchor = 0;  // sample index
        uint32_t key = 0;     // its key
        int32_t dx = 0, dy = 0;
    };
    // Prediction of the plane at integer site (X, Y) (1/256 pixel), anchor at (Xa, Ya).
    static int64_t predict(const Plane& p, int64_t X, int64_t Y, int64_t Xa, int64_t Ya) {
        return int64_t(p.key) + ((int64_t(p.dx) * (X - Xa) + int64_t(p.dy) * (Y - Ya)) >> kSlopeFrac);
    }

private:
    void coords(const TileContext& ctx);
    Plane plane_at(const TileContext& ctx, const uint32_t* words, uint32_t anchor) const;

    std::vector<int64_t> X_, Y_;
    std::vector<uint32_t> keys_;
    mutable uint32_t last_samples_ = 64;
    mutable char name_buf_[16][12] = {};
};

}  // namespace stochz
