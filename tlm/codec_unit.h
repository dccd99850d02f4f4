// The depth codec as a timed block, in one of Paper I's placements
// (codec.placement; docs/ARCHITECTURE.md "Compressed depth cache"):
//
//  post    depth cache -> CodecUnit -> bus. The depth cache allocates whole
//          uncompressed tiles (its line = the tile, moved as one transaction
//          on `from_cache`). A miss reads the tile's header through the
//          tile-table cache, then only the tile's compressed lines, and
//          decompresses; a dirty eviction compresses, writes the lines it
//          needs and updates the header.
//  pre     depth unit -> CodecUnit -> depth cache -> bus. The cache holds
//          compressed tiles in a variable number of 64-byte lines keyed by
//          their memory address, so a compressed tile takes fewer lines.
//          RAW tiles bypass the codec per line (only touched lines are read);
//          compressed tiles are loaded whole, decompressed, tested, merged and
//          recompressed (store). A tile that failed compression stays RAW
//          until a triangle overwrites all of it (Paper I §3).
//  hybrid  pre with opportunistic depth offset, plus the post-cache brute
//          force on eviction: when a dirty line of a RAW tile leaves the cache
//          and every line of the tile is present (peek), the tile is
//          compressed and its compressed lines are written instead.
//  none    the RAW codec: every line passes through unchanged, no time.
//
// Timing: the compressor and the decompressor are pipelines with a latency
// (codec.compress_cycles) and a throughput (a new tile every
// codec.compress_interval_cycles), each booked on its own SlotCalendar, so
// calls queue in simulated time whatever order they arrive in.
#pragma once
#include <memory>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>

#include "rtl_models/codec.h"
#include "rtl_models/raster_core.h"
#include "rtl_models/sample_pattern.h"
#include "rtl_models/tile_table.h"
#include "tlm/codec_port.h"
#include "tlm/config.h"
#include "tlm/memory_map.h"
#include "tlm/timing.h"

namespace stochz {

class CacheBlock;

class CodecUnit : public sc_core::sc_module, public CodecPort {
public:
    enum class Placement { None, Pre, Post, Hybrid };

    tlm_utils::simple_target_socket_optional<CodecUnit> from_cache;       // none/post: the depth cache's misses and write-backs
    tlm_utils::simple_initiator_socket<CodecUnit> to_memory;              // none/post: the bus; pre/hybrid: the depth cache
    tlm_utils::simple_initiator_socket_optional<CodecUnit> to_tile_table; // headers (compressing codecs)

    // `codec`: a codec to use instead of make_codec(cfg.codec) (testbenches).
    CodecUnit(sc_core::sc_module_name name, const Config& cfg, const MemoryMap& map, const SamplePattern& pattern,
              const TileGeometry& geo, const DepthGlobals* globals, std::unique_ptr<TileCodec> codec = nullptr);
    TileCodec& codec() { return *codec_; }
    Placement placement_kind() const { return placement_; }
    // "none" for RAW: nothing is compressed anywhere.
    const char* placement() const;
    bool pre_cache() const { return placement_ == Placement::Pre || placement_ == Placement::Hybrid; }
    bool needs_functions() const override { return codec_->needs_functions(); }
    // Pre/hybrid: the depth cache (stale lines of a shrunk tile are dropped;
    // hybrid installs its eviction hook there).
    void attach_depth_cache(CacheBlock* cache);

    // A tile as the depth unit holds it between load and store (tlm/codec_port.h).
    using Tile = CodecPort::Tile;
    // Pre-cache: reads the h.lines compressed lines of `tile` through the
    // depth cache from `at`, decompresses; returns when the words are ready.
    sc_time load(uint32_t tile, const TileHeader& h, Tile& t, const sc_time& at) override;
    // Pre-cache (and post-cache eviction): compresses the tile from `at` and
    // writes its lines (RAW if no mode fits); `now` is the new header.
    sc_time store(uint32_t tile, const TileHeader& old, Tile& t, const RefHint* hint, const sc_time& at,
                  TileHeader& now) override;
    // The depth unit works on `tile` from its header read to its header write:
    // the hybrid eviction hook leaves that tile alone meanwhile.
    void begin_tile(uint32_t tile) override { busy_tile_ = int64_t(tile); }
    // The next frame of a sequence starts (caches flushed and emptied): no
    // tile keeps functions or a cached context from the old frame.
    void begin_frame() {
        resident_.clear();
        ctx_tile_ = -1;
        busy_tile_ = -1;
    }
    void end_tile() override { busy_tile_ = -1; }

    // Post-cache function codecs (Paper I: "we performed the compression
    // pre-cache, but reserved enough cache lines to keep the tile data
    // uncompressed in the cache"): the cache holds the tile's words, and the
    // codec keeps the tile's functions beside them while it is cached; the
    // depth unit merges each triangle's function here (written[i] != 0: the
    // triangle wrote sample i) and the write-back compresses with them.
    bool post_functions() const { return placement_ == Placement::Post && codec_->needs_functions(); }
    // f == nullptr: the samples were written by the shader's depth output,
    // not by any function (they can no longer be function-encoded).
    void merge_function(uint32_t tile, const StoredFunction* f, const uint8_t* written) override;

    // Untimed decode of a tile from `lines` (its stored lines), for readback
    // and debug; false on a malformed tile.
    bool decode(uint32_t tile, const TileHeader& h, const uint8_t* lines, uint32_t* words);
    // Debug view of a tile's words as the depth unit would see them now (pre: through the cache).
    void debug_tile(uint32_t tile, uint32_t* words);

    // After the frame: each tile's mode and stored size, from the tile table in memory.
    void survey(const uint8_t* memory);
    const std::vector<uint8_t>& tile_modes() const { return tile_mode_; }     // 0xff = clear
    const std::vector<uint32_t>& tile_stored_bytes() const { return tile_stored_; }
    void report(nlohmann::json& stats) const;

    // For testbenches.
    uint64_t compress_calls() const { return compress_calls_; }
    uint64_t decompress_calls() const { return decompress_calls_; }

private:
    void b_transport(tlm::tlm_generic_payload& gp, sc_core::sc_time& delay);
    unsigned int transport_dbg(tlm::tlm_generic_payload& gp);
    const TileContext& context(uint32_t tile);
    sc_time header_read(uint32_t tile, const sc_time& at, TileHeader& h);
    sc_time header_write(uint32_t tile, const TileHeader& h, const sc_time& at);
    TileHeader header_peek(uint32_t tile);
    sc_time line_io(tlm::tlm_command cmd, uint64_t addr, uint8_t* data, const sc_time& at);
    // Books the compressor or decompressor; returns when its result is ready.
    sc_time book(SlotCalendar& port, const sc_time& at, const sc_time& interval, const sc_time& latency,
                 const char* what, uint32_t tile);
    bool on_depth_evict(uint64_t addr, const sc_time& at, sc_time& done);

    Config::Codec cfg_;
    Placement placement_;
    std::unique_ptr<TileCodec> codec_, brute_owned_;
    TileCodec* brute_ = nullptr;  // hybrid's post-cache brute-force depth offset
    MemoryMap map_;
    const SamplePattern& pattern_;
    TileGeometry geo_;
    const DepthGlobals* globals_;
    DepthFormat format_;
    bool timed_;
    sc_time c_lat_, c_int_, d_lat_, d_int_;
    uint32_t transaction_bytes_;
    SlotCalendar compress_port_, decompress_port_;
    CacheBlock* depth_cache_ = nullptr;
    int64_t busy_tile_ = -1;
    int trace_ = -1;
    bool want_sites_;
    TileContext ctx_;
    int64_t ctx_tile_ = -1;
    std::vector<SampleSite> sites_;
    std::vector<uint8_t> lines_, hybrid_lines_;   // staging for compressed lines
    std::vector<uint32_t> post_words_;
    std::unique_ptr<TileFunctions> post_fns_;
    TileFunctions& resident(uint32_t tile);
    std::unordered_map<uint32_t, std::unique_ptr<TileFunctions>> resident_;  // post-cache function codecs
    tlm::tlm_generic_payload gp_, hgp_;
    uint64_t compress_calls_ = 0, decompress_calls_ = 0, lines_forwarded_ = 0;
    uint64_t compress_ok_ = 0, compress_failures_ = 0, recompressions_ = 0, lines_out_ = 0, lines_in_ = 0;
    uint64_t header_reads_ = 0, header_writes_ = 0, clear_fills_ = 0, stale_lines_dropped_ = 0;
    uint64_t evict_peeks_ = 0, evict_incomplete_ = 0, evict_compressed_ = 0, evict_failed_ = 0;
    std::vector<uint8_t> tile_mode_;
    std::vector<uint32_t> tile_stored_;
    nlohmann::json survey_;
};

// The depth functions a triangle gives the samples of tile (tile_x, tile_y),
// exactly as the rasterizer evaluates them (TriangleSetup::block_function):
// one plane, one screen-form descriptor, or with raster.descriptor_origin =
// grid8 / local one descriptor per 8x8 block of the tile holding a sample i
// with want[i] (a tile of at most 8x8 pixels lies in one block). Clears `out`;
// fn_of[i] = the index in `out` of sample i's function, for every i with want[i].
void tile_functions(const TriangleSetup& s, const TileGeometry& geo, int tile_x, int tile_y, const uint8_t* want,
                    std::vector<StoredFunction>& out, uint8_t* fn_of);

}  // namespace stochz
