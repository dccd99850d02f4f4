// HiZ unit: coarse depth test of each tile against its coarse entry, read
// and written through the HiZ cache on the memory bus (Paper IV).
//   none     every tile is ambiguous; no coarse buffer traffic
//   forward  zmin/zmax test and forward update (rtl_models/hiz_core.h)
//   oracle   the exact per-sample test against the current depth buffer (upper bound)
//   zmask    Paper IV's layered entries with a selection mask, per ZMASK tile
//            of hiz.zmask_samples samples (rtl_models/hiz_zmask.h)
//   packed_zmask  ZMASK with 128-sample, two-layer tiles; plain 28 B entries in
//            the HiZ cache, packed to 16 B (4e11m bounds, 82-bit block-compressed
//            mask) in memory (rtl_models/hiz_packed.h; see below)
//   tzslice  a bound per 4x4x1 time slice, forward + instant exact feedback
//            (rtl_models/hiz_tzslice.h)
// Culled tiles stop here; the rest go to the depth unit with the decision.
//   instant_feedback / feedback   FORWARD plus the depth unit's exact zmax of
//            each tile it wrote, applied at once or after the time it takes
//            to arrive (hiz.feedback_latency_ns on top of the pipeline's own),
//            then after hiz.feedback_delay_tiles more tiles passed HiZ (FIFO)
// `feedback_in` is the depth unit's channel back to HiZ; FORWARD and ZMASK
// ignore it.
// Less and greater representations: ZMASK, PACKED ZMASK and TZSLICE keep a
// direction bit per entry and convert conservatively when the compare
// direction flips (zmask_update / tzslice_forward_update). FORWARD keeps both
// zmin and zmax, so it needs no conversion; the feedback algorithms drop a
// zmax message when a write that may raise depths (greater, always,
// not-equal) followed the triangle it describes.
//
// PACKED ZMASK cache model: memory holds 16 B packed tiles, four to a 64 B
// line, and the HiZ cache (CacheBlock) moves 64 B lines, so the bus sees
// 64 B transfers. A cache line holds the four tiles uncompressed (112 B):
// the unit keeps the plain entries of every line the cache holds (a shadow,
// valid while the cache still holds the line; on a miss the line is decoded
// from the packed bytes memory returned) and writes the packed form into the
// cache, which is what an eviction writes back: compression on eviction.
// The cache's capacity is counted in 112 B lines (cache_config()).
#pragma once
#include <deque>
#include <unordered_map>
#include <functional>
#include <map>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>

#include "rtl_models/hiz_packed.h"
#include "rtl_models/hiz_tzslice.h"
#include "rtl_models/hiz_zmask.h"
#include "rtl_models/shader_core.h"
#include "tlm/config.h"
#include "tlm/memory_map.h"
#include "tlm/payloads.h"
#include "tlm/pipe_socket.h"
#include "tlm/timing.h"

namespace stochz {

class AtHizStage;

// A ZMASK core in place of the C++ one (hiz.core=rtl, tlm/hiz_zmask_rtl.h):
// one operation tests entry `e` of one ZMASK tile (Listing 1) and computes
// its update (Listings 3-4 under the draw's rules); returns the time it took.
class ZMaskCore {
public:
    virtual ~ZMaskCore() = default;
    virtual sc_core::sc_time run(CompareFunc f, bool depth_write, bool full_cover_update, const ZMaskEntry& e,
                                 const ZMaskSamples& covered, uint32_t lo, uint32_t hi, CoarseDecision& decision,
                                 ZMaskEntry& updated) = 0;
};

struct CoarseDecisionRecord {
    uint32_t triangle_id, tile_index;
    CoarseDecision decision;
};

class HizUnit : public sc_core::sc_module {
public:
    PipeTargetSocket<TileTxn> tiles_in;
    PipeInitiatorSocket<TileTxn> tiles_out;
    PipeTargetSocket<FeedbackTxn> feedback_in;
    tlm_utils::simple_initiator_socket<HizUnit> to_cache;

    HizUnit(sc_core::sc_module_name name, const Config& cfg, const MemoryMap& map);

    // ORACLE (the upper bound no hardware reaches): the exact per-sample test
    // against the depth buffer as it is, read line by line with `read_line`
    // (debug access through the depth cache: no traffic, no time).
    using LineReader = std::function<void(uint64_t addr, uint8_t* line)>;
    void set_oracle(const SamplePattern* pattern, const TileGeometry* geo, LineReader read_line,
                    std::function<bool(uint32_t tile)> tile_cleared) {
        oracle_pattern_ = pattern;
        oracle_geo_ = geo;
        oracle_read_ = std::move(read_line);
        tile_cleared_ = std::move(tile_cleared);
    }

    // Per-draw fragment shader state (indexed by TriangleSetup::draw); the
    // rules of rtl_models/shader_core.h restrict the test and update. Null: all early Z.
    void set_shader_states(const std::vector<ShaderState>* s) { shaders_ = s; }

    // PACKED ZMASK: whether the HiZ cache holds the line at addr (no side effects).
    void set_cache_residency(std::function<bool(uint64_t)> f) { resident_ = std::move(f); }

    // Coarse-buffer bytes a depth tile, and the HiZ cache as configured for
    // the algorithm (PACKED ZMASK: as many 64 B lines as 112 B entries fit).
    static uint64_t coarse_bytes_per_tile(const Config& cfg);
    static CacheConfig cache_config(const Config& cfg);
    // The fast clear of every coarse entry in memory (before the frame).
    void fast_clear(uint8_t* memory) const;
    // Interval bounding every sample of `tile` according to its coarse
    // entries in memory (the union over ZMASK / PACKED tiles and slices).
    CoarseEntry coarse_interval(const uint8_t* memory, uint32_t tile) const;
    // Per depth tile: the coarse zmax key (coarse_interval) and the number of
    // tiles culled there, for a coarse-error map (read memory after the flush).
    struct TileCoarseStat { uint32_t zmax_key, culled; };
    std::vector<TileCoarseStat> tile_coarse_stats(const uint8_t* memory) const;

    // Record every coarse decision (for the conservativeness checker).
    void record_decisions(std::vector<CoarseDecisionRecord>* log) { log_ = log; }
    // hiz.core=rtl: ZMASK tiles go through `core`; the time its operations
    // take is the HiZ latency of the tile (instead of hiz.latency_cycles).
    void attach_zmask_core(ZMaskCore* core) { zcore_ = core; }
    // timing.mode=at: `stage` calls on_tile_at as each tile issues; the test
    // runs then and its coarse-entry accesses become the stage's job.
    void attach_at(AtHizStage* stage) { at_ = stage; }
    void on_tile_at(TileTxn& t) {
        sc_time d = SC_ZERO_TIME;
        on_tile(t, d);
    }
    void report(nlohmann::json& stats) const;
    sc_time last_retire() const { return pipe_.last_retire(); }
    const std::vector<uint32_t>& culls_per_tile() const { return culls_per_tile_; }

private:
    void on_tile(TileTxn& t, sc_time& delay);
    AtHizStage* at_ = nullptr;
    void on_feedback(FeedbackTxn& f, sc_time& delay);
    sc_time line_access(tlm::tlm_command cmd, uint64_t addr, uint8_t* data, const sc_time& at);

    CoarseDecision zmask_tile(const TileTxn& t, sc_time& at);
    ZMaskEntry load_sub(uint32_t tile, int k, sc_time& ready, const sc_time& at);
    void store_sub(uint32_t tile, int k, const ZMaskEntry& e, const sc_time& at);
    uint64_t sub_addr(uint32_t tile, int k) const { return map_.hiz_addr(tile) + uint64_t(k) * zbytes_; }
    // PACKED ZMASK
    bool packed_ = false;
    std::vector<ZMaskEntry> shadow_;  // plain entries of the lines the HiZ cache holds
    std::function<bool(uint64_t)> resident_;
    uint64_t packed_line_decodes_ = 0, packed_forced_writes_ = 0, packed_forced_blocks_ = 0;
    // TZSLICE
    bool tz_ = false;
    TzSliceLayout tz_layout_;
    TzSliceCoverage tz_cov_;
    std::vector<int> tz_slice_of_;
    CoarseDecision tzslice_tile(const TileTxn& t, sc_time& at);
    void tzslice_after(const TileTxn& t, const sc_time& at);
    TzSliceEntry tz_read(uint32_t tile, sc_time& at);
    void tz_write(uint32_t tile, const TzSliceEntry& e, const sc_time& at);
    void read_tile_keys(const TileTxn& t, std::vector<uint32_t>& keys);
    uint64_t tz_feedback_tightened_ = 0;
    uint64_t direction_switches_ = 0;  // entries converted Less <-> Greater (ZMASK family, TZSLICE)
    CoarseDecision oracle_tile(const TileTxn& t);
    bool oracle_ = false;
    const SamplePattern* oracle_pattern_ = nullptr;
    const TileGeometry* oracle_geo_ = nullptr;
    LineReader oracle_read_;
    std::vector<uint32_t> oracle_words_;
    std::function<bool(uint32_t)> tile_cleared_;
    void apply_feedback(const FeedbackMessage& m, sc_time& at);
    void drain_feedback(sc_time& at, uint64_t seen);

    // Feedback algorithms: messages wait in arrival order until a tile test
    // at or after their arrival time; a message is dropped when the tile saw
    // a write that may raise depths (greater-than, always, not-equal) after
    // the triangle it describes.
    bool feedback_ = false, instant_ = false;
    std::multimap<sc_time, FeedbackMessage> pending_;
    // ...then the tile FIFO: (HiZ tile count when the message got in, message).
    std::deque<std::pair<uint64_t, FeedbackMessage>> fifo_;
    uint64_t delay_tiles_ = 0;
    std::vector<uint32_t> last_raise_;  // per tile: 1 + id of the last triangle that may raise depths
    uint64_t feedback_applied_ = 0, feedback_tightened_ = 0, feedback_stale_ = 0;
    // Observed feedback delay (Paper IV Fig. 7's x axis, measured): for each
    // tile sent downstream, HiZ's tile count and time then; at apply time the
    // message's delay in tiles HiZ processed meanwhile and in ns.
    struct SentTile { uint64_t seq; sc_core::sc_time at; };
    std::unordered_map<uint64_t, SentTile> sent_;
    std::vector<uint64_t> observed_delay_tiles_;
    double observed_delay_ns_sum_ = 0;
    void observe_feedback(const FeedbackMessage& m, const sc_core::sc_time& at);

    bool enabled_, zmask_;
    int zn_, zl_;
    uint32_t zbytes_;
    bool timed_;
    std::vector<ZMaskSamples> sub_cov_;
    std::vector<ZMaskEntry> sub_entry_;
    ZMaskCore* zcore_ = nullptr;      // hiz.core=rtl
    std::vector<ZMaskEntry> sub_upd_;  // its updated entries
    sc_core::sc_time zcore_time_;      // its operations' time for the current tile
    DepthFormat format_;
    uint32_t samples_per_tile_;
    MemoryMap map_;
    sc_time latency_;
    InOrderPipe pipe_;
    tlm::tlm_generic_payload gp_;
    std::vector<CoarseDecisionRecord>* log_ = nullptr;
    const std::vector<ShaderState>* shaders_ = nullptr;  // fragment shader state per draw
    HizRules rules_of(const TileTxn& t) const {
        return shaders_ ? hiz_rules((*shaders_)[t.setup->draw]) : HizRules{};
    }
    std::vector<uint32_t> culls_per_tile_;
    int trace_ = -1;
    uint64_t tested_ = 0, culled_ = 0, passed_ = 0, ambiguous_ = 0, updates_ = 0, feedback_msgs_ = 0;
    double culled_16_ = 0;
};

}  // namespace stochz
