// AHAM11 (Paper II, Andersson, Hasselgren, Akenine-Moller 2011): depth
// compression for stochastic motion blur on sample data alone.
//   1. clustering: the depths of the non-cleared samples are binned into
//      kBins bins over [zmin, zmax]; the longest run of empty bins splits the
//      tile into two layers (one layer if there is no empty bin);
//   2. per layer one predictor, fitted to representative points found by data
//      reduction (min/max-depth midpoints of a 2x2 or 2x2x2 grid of the
//      layer's bounding box, missing cells filled as §3.2 says):
//        mode 0 Patch(x,y)   z = a + bx + cy + dxy
//        mode 1 Plane(x,y,t) z = a + bx + cy + dt
//        mode 2 Patch(x,y,t) z = (1-t) P0(x,y) + t P1(x,y)
//   3. residuals: unsigned k-bit corrections above the predictor (a is the
//      layer's minimum offset), the value 2^k - 1 reserved for "cleared";
//   4. the fewest lines N by Eq. 6 over all 12 layer/mode combinations.
// The decoder evaluates the predictors in fixed point (int64) on integer
// sample coordinates, so encoder and decoder agree bit for bit; the fit
// itself (encoder only) may use doubles since its result is stored.
// Needs TileContext::sites (x, y, t of every sample). Bit layouts, fixed-point
// formats and the choices the paper leaves open: docs/CODECS_SAMPLE.md.
#pragma once
#include <vector>

#include "codec.h"

namespace stochz {

// The 64-bit tile-table header of Paper II §4 (one word a tile in the paper's
// tile table). In stochz the tile table keeps N (lines) and the mode bits
// (tile-table mode = mode_bits1 | mode_bits2 << 2); zmin/zmax are HiZ data.
// This struct is the paper's layout, for accounting and tests.
//   ns = 64:  N 2 bits | mode bits 1 (2) | mode bits 2 (2) | zmin 29 | zmax 29
//   ns = 256: N 4 bits | mode bits 1 (2) | mode bits 2 (2) | zmin 28 | zmax 28
// zmin/zmax are the top bits of the 32-bit order key, zmin rounded down and
// zmax up (decoded zmax = q << s | (2^s - 1)).
struct Aham11Header {
    uint32_t N = 0;        // lines, 0 = uncompressed
    uint32_t mode_bits1 = 0, mode_bits2 = 0;
    uint32_t zmin_q = 0, zmax_q = 0;
    static uint32_t n_bits(uint32_t ns) { return ns <= 64 ? 2 : 4; }
    static uint32_t z_bits(uint32_t ns) { return ns <= 64 ? 29 : 28; }
    uint64_t pack(uint32_t ns) const;
    static Aham11Header unpack(uint64_t w, uint32_t ns);
    // Quantised from keys: zmin down, zmax up.
    void set_bounds(uint32_t zmin_key, uint32_t zmax_key, uint32_t ns);
    uint32_t zmin_key(uint32_t ns) const { return zmin_q << (32 - z_bits(ns)); }
    uint32_t zmax_key(uint32_t ns) const {
        const uint32_t s = 32 - z_bits(ns);
        return (zmax_q << s) | ((1u << s) - 1u);
    }
};

class Aham11Codec : public TileCodec {
public:
    static constexpr uint32_t kBins = 32;  // clustering bins (one 32-bit occupancy word)
    // Fixed-point formats of the stored coefficients (int32): coordinates X, Y
    // in 1/256 pixel from the tile's smallest site, T = round(t 2^20) (fine
    // enough that fast motion is not lost to the rounding of t).
    static constexpr int kFracXY = 12;   // b, c: key per X unit, Q19.12
    static constexpr int kFracXY2 = 24;  // d (xy): key per X unit^2, Q7.24
    static constexpr int kFracT = 20;    // d (t) of Plane(x,y,t): key per T unit, Q11.20
    static constexpr int kTBits = 20;
    static constexpr int kTScale = 1 << kTBits;

    enum Pred : uint8_t { PatchXY = 0, PlaneXYT = 1, PatchXYT = 2 };

    const char* name() const override { return "aham11"; }
    // "aham<m>" for one layer, "aham<m1><m2>" for two (m = predictor mode 0..2).
    const char* mode_name(uint8_t mode) const override;
    CompressResult compress(const TileContext& ctx, TileSamples& in, uint8_t* out) override;
    bool decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                    TileSamples& out) override;

    // Tile-table mode of a layer configuration (Paper II mode bits), 0 if invalid.
    static uint8_t mode_of(int pred0, int pred1 /* -1: one layer */);
    static bool valid_mode(uint8_t mode) { return (mode & 3) != 0; }
    static uint32_t predictor_bits(int pred) { return pred == PatchXYT ? 256 : 128; }
    // Eq. 6: lines for per-sample residual width k, given the layer predictors.
    static uint32_t lines_eq6(uint32_t ns, uint32_t k, int pred0, int pred1);
    // Residual width the decoder derives from N lines (k of §4, capped at 32).
    static int residual_bits(uint32_t ns, uint32_t lines, int pred0, int pred1);

    // The Paper II header of the last tile compressed (for tile-table accounting).
    const Aham11Header& last_header() const { return header_; }

    // One fitted predictor in its stored form.
    struct Predictor {
        int pred = PatchXY;
        uint32_t a = 0;     // constant, mod 2^32 (the layer's smallest offset)
        int32_t q[7] = {};  // PatchXY: b c d; PlaneXYT: b c d(t); PatchXYT: b0 c0 d0 da b1 c1 d1
        // The predictor without a, in keys, at integer site (X, Y, T).
        int64_t base(int64_t X, int64_t Y, int64_t T) const;
    };

private:
    struct Coords {
        std::vector<int32_t> X, Y, T;
    };
    bool coords(const TileContext& ctx);
    Predictor fit(const TileContext& ctx, const uint32_t* keys, const std::vector<uint32_t>& idx, int pred) const;

    Coords c_;
    Aham11Header header_;
    std::vector<uint32_t> keys_, all_, layer_[2];
    std::vector<uint8_t> in_layer1_;
    std::vector<int64_t> xs_, ys_;
};

}  // namespace stochz
