// Depth unit: per-sample depth test and write of each tile, read-modify-write
// through the depth cache, tile headers through the tile-table cache.
//
// Up to `tiles_in_flight` tiles overlap (their line fetches run in parallel),
// so a later triangle's tile can be fetched while an earlier one is tested.
// The tile scoreboard is the interlock that keeps API order per sample: a tile
// may not start reading a screen tile until the previous in-flight access to
// the same screen tile has written it back. Data is updated in arrival order
// (the order the rasterizer emitted, which is API order per tile).
//
// Lines: a RAW tile is read per 64-byte line, and only the lines the
// triangle covers; a line that is fully covered by a tile HiZ proved to pass
// is written without being read. A cleared tile (tile-table clear bit) is
// never read: its lines are created with the clear value.
//
// With a pre-cache codec (attach_codec; tlm/codec_unit.h) compressed tiles are
// loaded whole through the codec, tested, merged and stored again; RAW tiles
// keep the per-line path above until a triangle overwrites all of them.
#pragma once
#include <memory>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>

#include "rtl_models/codec.h"
#include "tlm/config.h"
#include "tlm/memory_map.h"
#include "tlm/payloads.h"
#include "tlm/pipe_socket.h"
#include "tlm/timing.h"

namespace stochz {

class CodecPort;
class AtDepthStage;

class DepthUnit : public sc_core::sc_module {
public:
    PipeTargetSocket<TileTxn> tiles_in;
    PipeInitiatorSocket<FeedbackTxn> feedback_out;
    tlm_utils::simple_initiator_socket<DepthUnit> to_depth_cache;
    tlm_utils::simple_initiator_socket<DepthUnit> to_tile_table;

    DepthUnit(sc_core::sc_module_name name, const Config& cfg, const MemoryMap& map,
              const SamplePattern& pattern, const TileGeometry& geo);

    void report(nlohmann::json& stats) const;
    sc_time last_retire() const { return pipe_.last_retire(); }
    // Observed interlock waits: tiles whose start was held by the scoreboard.
    uint64_t interlock_stalls() const { return interlock_stalls_; }

    // For testbenches: issue and completion time of every tile, in order.
    struct TileTiming { uint32_t tile_index, triangle_id; sc_time issue, done; };
    void record_timing(std::vector<TileTiming>* log) { timing_log_ = log; }
    // Pre-cache or hybrid placement: compressed tiles go through `codec`.
    void attach_codec(CodecPort* codec);
    // Post-cache function codec: each triangle's function is merged at the codec.
    void attach_post_function_codec(CodecPort* codec);
    // hiz.feedback_trigger=eviction: the depth cache evicted the line at
    // [line_addr, +line_bytes) at `at`; each depth tile in it that was written
    // since its last message sends its exact bounds to HiZ now.
    void on_depth_evict(uint64_t line_addr, uint32_t line_bytes, const sc_core::sc_time& at);
    // timing.mode=at: each tile's accesses become a job of `stage` (tlm/at_job.h);
    // its feedback leaves when the stage has finished the tile (deliver_feedback).
    void attach_at(AtDepthStage* stage) { at_ = stage; }
    void deliver_feedback(const FeedbackMessage& m);
    // The next frame of a sequence starts: no tile has bounds left to send.
    void begin_frame() {
        for (UnsentBounds& u : unsent_) u = UnsentBounds{};
    }

private:
    void on_tile(TileTxn& t, sc_time& delay);
    sc_time line_access(tlm_utils::simple_initiator_socket<DepthUnit>& port, tlm::tlm_command cmd,
                        uint64_t addr, uint8_t* data, const sc_time& at);
    // The exact [lo, hi] keys of the tile after this access, for feedback.
    void tile_bounds(const TileTxn& t, bool whole, const uint8_t* held, uint32_t& lo, uint32_t& hi);
    void send_feedback(const TileTxn& t, bool whole, const uint8_t* held, const sc_time& done, const sc_time& now);

    const SamplePattern& pattern_;
    TileGeometry geo_;
    MemoryMap map_;
    DepthFormat format_;
    bool timed_;
    double clock_mhz_;
    uint32_t samples_per_cycle_;
    InOrderPipe pipe_;
    sc_time compute_free_;
    std::unordered_map<uint32_t, sc_time> scoreboard_;  // screen tile -> last in-flight write done
    std::vector<uint32_t> words_;
    tlm::tlm_generic_payload gp_;
    std::vector<TileTiming>* timing_log_ = nullptr;
    bool feedback_ = false;
    sc_time feedback_latency_;
    uint64_t feedback_sent_ = 0;
    // hiz.feedback_trigger=eviction: per depth tile, the bounds after its last
    // update that wrote samples, not yet sent (the tile is unchanged since, so
    // they are its exact bounds at any later eviction), its triangle, and when
    // that update completed (its bounds are not known before).
    struct UnsentBounds { bool valid = false; uint32_t lo = 0, hi = 0, triangle_id = 0; sc_time done; };
    bool on_eviction_ = false;
    std::vector<UnsentBounds> unsent_;
    uint64_t evictions_seen_ = 0;
    int trace_ = -1;
    uint64_t tiles_ = 0, tested_ = 0, passed_ = 0, written_ = 0;
    uint64_t lines_read_ = 0, lines_written_ = 0, lines_write_only_ = 0, tiles_cleared_ = 0;
    uint64_t header_reads_ = 0, header_writes_ = 0, interlock_stalls_ = 0;
    // Pre-cache codec.
    AtDepthStage* at_ = nullptr;
    CodecPort* codec_ = nullptr;         // CodecUnit, or a capture / replay stand-in (tlm/codec_port.h)
    CodecPort* post_fn_codec_ = nullptr;
    std::vector<uint8_t> written_mask_;
    std::vector<uint8_t> fn_of_;                // per sample: which of tile_fns_ wrote it
    std::vector<StoredFunction> tile_fns_;      // the triangle's functions in the current tile
    std::vector<uint8_t> block_mask_;           // post-cache: the written samples of one of them
    std::unique_ptr<TileFunctions> fns_;
    std::vector<uint32_t> before_;
    bool opportunistic_ = false, headers_shared_ = false;
    uint64_t tiles_loaded_ = 0, tiles_stored_ = 0, raw_partial_updates_ = 0, raw_full_overwrites_ = 0;
};

}  // namespace stochz
