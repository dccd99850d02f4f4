// The depth unit's side of the codec that is not a socket: a pre-cache codec
// loads and stores whole tiles for it (Paper I), and a post-cache function
// codec takes each triangle's function. CodecUnit implements it; the capture
// tap (tlm/capture.h) and the replay harness (tlm/replay.h) put their own
// implementation between the two, so this link is recorded and replayed like
// the socket links.
#pragma once
#include <cstdint>

#include <systemc>

#include "rtl_models/codec.h"
#include "rtl_models/tile_table.h"

namespace stochz {

class CodecPort {
public:
    // A tile as the depth unit holds it between load and store.
    struct Tile {
        uint32_t* words = nullptr;    // samples_per_tile words, tile order
        TileFunctions* fns = nullptr; // function codecs only
        bool refs_valid = false;      // depth offset: the references it was decoded with
        uint32_t ref_lo = 0, ref_hi = 0;
    };
    virtual ~CodecPort() = default;
    virtual bool needs_functions() const = 0;
    // Pre-cache: reads the h.lines compressed lines of `tile` through the
    // depth cache from `at`, decompresses; returns when the words are ready.
    virtual sc_core::sc_time load(uint32_t tile, const TileHeader& h, Tile& t, const sc_core::sc_time& at) = 0;
    // Pre-cache (and post-cache eviction): compresses the tile from `at` and
    // writes its lines (RAW if no mode fits); `now` is the new header (it may
    // be the same object as `old`: `old` is read before `now` is written).
    virtual sc_core::sc_time store(uint32_t tile, const TileHeader& old, Tile& t, const RefHint* hint,
                                   const sc_core::sc_time& at, TileHeader& now) = 0;
    // The depth unit works on `tile` from its header read to its header write.
    virtual void begin_tile(uint32_t tile) = 0;
    virtual void end_tile() = 0;
    // Post-cache function codecs: the triangle's function (null: written by
    // the shader's depth output) owns the samples with written[i] != 0.
    virtual void merge_function(uint32_t tile, const StoredFunction* f, const uint8_t* written) = 0;
};

}  // namespace stochz
