// Depth codec interface (Papers I-III): a tile in, a whole number of 64-byte
// lines out, losslessly. Placement (pre-cache, post-cache, hybrid) is the
// cache organisation's business, not the codec's (as in ATTILA); see
// tlm/codec_unit.h. Bit layouts of every codec: docs/CODECS.md.
//
// Two families:
//  - sample codecs (depth offset, anchor, AHAM11) see only the stored words;
//  - function codecs (plane encoding, GPE) store the rasterizer's exact depth
//    functions and a per-sample index, and rebuild each word by evaluating the
//    function at the sample's (x, y, t, u, v) with the same fp32 arithmetic the
//    rasterizer used; they need TileSamples::fns and TileContext::sites.
// Cleared samples are those whose word equals TileContext::clear_word; every
// codec restores them exactly (each paper has its own way to mark them).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "depth_format.h"
#include "depth_function.h"
#include "depth_plane.h"

namespace stochz {

constexpr uint32_t kLineBytes = 64;
constexpr uint32_t kMaxCodecTileSamples = 4096;  // = kMaxTileSamples (raster_core.h)

// Where sample i of a tile is, for evaluating a depth function there.
// (x, y) are pixel positions on the 1/256 grid (sample_x/sample_y of
// raster_core.h), (t, u, v) the sample's time and lens position.
struct SampleSite {
    float x, y, t, u, v;
};

// What a codec knows about a tile besides its contents.
struct TileContext {
    DepthFormat format = DepthFormat::Unorm24;
    uint32_t clear_word = 0xffffff;  // clear_word(format)
    uint32_t n = 0;                  // samples in the tile = tile_w * tile_h * tile_n
    uint32_t tile_w = 8, tile_h = 8, tile_n = 1;  // order: pixel row-major, then slot
    // Function codecs only (nullptr otherwise): n sites, and the frame's globals.
    const SampleSite* sites = nullptr;
    const DepthGlobals* globals = nullptr;
    uint32_t raw_lines() const { return (n * 4 + kLineBytes - 1) / kLineBytes; }
};

// One depth function as the rasterizer evaluated it: a static plane
// (kind == StaticPlane, `plane` used) or a Paper III descriptor (`fn.k`,
// `fn.at` and `fn.motion_vectors` used; fn.kd is not stored and need not be
// filled). fn.at is the descriptor's expansion point: all 0 in Paper III's
// screen form, the 8x8 block's corner with raster.descriptor_origin=grid8,
// and a point in (x, y, t, u, v) per block with =local.
struct StoredFunction {
    DepthFunctionKind kind = DepthFunctionKind::StaticPlane;
    DepthPlane plane;
    DepthFunction fn;
    // The stored word this function gives at `site` (exactly as the rasterizer).
    uint32_t word_at(const SampleSite& site, const TileContext& ctx) const;
};

constexpr uint8_t kNoFunction = 0xff;  // sample not produced by any function the tile holds
constexpr uint8_t kClearIndex = 0xfe;  // sample is cleared (word == clear_word)

// The functional form of a tile that function codecs keep.
struct TileFunctions {
    std::vector<StoredFunction> fns;
    uint8_t index[kMaxCodecTileSamples];  // per sample: into fns, or kNoFunction / kClearIndex
};

// Hints the depth unit has for opportunistic depth offset (Paper I §3.2.2):
// the references the tile had when it was read, and the triangle's
// conservative HiZ bounds in the tile; all as order keys (depth_key).
struct RefHint {
    bool prev_valid = false;      // the tile was decoded from a DO mode: prev refs known
    uint32_t prev_lo = 0, prev_hi = 0;
    bool tri_valid = false;       // a triangle wrote the tile since it was read
    uint32_t tri_lo = 0, tri_hi = 0;
    bool tri_covers_tile = false; // it overwrote every sample
};

// A tile's contents on its way into or out of a codec.
struct TileSamples {
    uint32_t* words = nullptr;      // n stored words, in tile order
    TileFunctions* fns = nullptr;   // function codecs: required on compress, filled on decompress
    const RefHint* hint = nullptr;  // opportunistic DO only; nullptr = brute force
    // Filled by decompress of a DO-family mode (for the next opportunistic compress).
    bool refs_valid = false;
    uint32_t ref_lo = 0, ref_hi = 0;
};

struct CompressResult {
    bool ok = false;     // false: no mode fits; the caller stores the tile RAW (mode 0)
    uint8_t mode = 0;    // tile-table mode, 1..15 (0 = RAW)
    uint32_t lines = 0;  // 64-byte lines written to `out` (< ctx.raw_lines() when ok)
};

class TileCodec {
public:
    virtual ~TileCodec() = default;
    virtual const char* name() const = 0;
    virtual bool needs_functions() const { return false; }
    // Name of a mode of this codec, for stats and images ("raw", "do14", "pe4"...).
    virtual const char* mode_name(uint8_t mode) const { return mode == 0 ? "raw" : "compressed"; }
    // `out` has room for ctx.raw_lines() lines; bytes past `lines` are not used.
    virtual CompressResult compress(const TileContext& ctx, TileSamples& in, uint8_t* out) = 0;
    // Decodes `lines` lines of mode `mode` (mode != 0) into out.words (and
    // out.fns for function codecs). Returns false on malformed input; never
    // crashes or reads past in[lines * 64).
    virtual bool decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                            TileSamples& out) = 0;
};

// RAW: words little-endian, the tile's full size; never compresses (mode 0).
class RawCodec : public TileCodec {
public:
    const char* name() const override { return "raw"; }
    CompressResult compress(const TileContext& ctx, TileSamples& in, uint8_t* out) override;
    bool decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                    TileSamples& out) override;
};

// RAW words of a tile (mode 0): what every placement reads and writes when a
// tile did not compress.
void raw_store(const uint32_t* words, uint32_t n, uint8_t* out);
bool raw_load(const uint8_t* in, uint32_t lines, uint32_t* words, uint32_t n);

// What selects and parameterises a codec (config keys codec.*).
struct CodecOptions {
    std::string name = "raw";      // raw | depth_offset | plane | combined | anchor | aham11 | gpe | ...
    bool do_opportunistic = false; // depth offset: grow refs from HiZ bounds (Paper I §3.2.2)
    uint32_t do_ref_bits = 16;     // depth offset refs: 16 (Paper I) or 32 (full precision)
    uint32_t do_max_percent = 100; // depth offset: largest mode, % of the raw lines (Paper I: 50)
    uint32_t pe_max_planes = 4;    // plane encoding: planes the format holds
};

// Codec by options; nullptr for a name it does not know or options it does not take.
std::unique_ptr<TileCodec> make_codec(const CodecOptions& opt);
inline std::unique_ptr<TileCodec> make_codec(const std::string& name) {
    CodecOptions o;
    o.name = name;
    return make_codec(o);
}

}  // namespace stochz
