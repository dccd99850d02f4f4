// The frame's event log (`stochz run --record` -> OUT/record.bin; the format
// is docs/RECORD.md): every tile access, cache event, bus transaction,
// feedback message and codec call, in simulated time, for `stochz view`.
//
// Blocks call the active recorder from single marked lines ("--record"), as
// they call TraceRecorder and Activity; with no recorder active each hook is
// one pointer test. Only loosely-timed runs are recorded (a functional run
// has no time; AT times its accesses after the functional work ran).
//
// Columnar: each table is a set of typed columns, buffered and appended to the
// file in batches of rows, so a large frame never holds its log in memory.
// The JSON footer names every table, column, batch offset and enumeration.
// Nothing here changes what a block does: the hooks only read (the coarse
// bounds through debug transport: no time, no replacement change).
#pragma once
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>

#include "rtl_models/depth_test_core.h"
#include "rtl_models/hiz_core.h"
#include "rtl_models/tile_table.h"
#include "tlm/memory_map.h"
#include "tlm/payloads.h"

namespace stochz {

class CacheBlock;

namespace rec {

// Enumerations stored in the log (their names are in the footer too).
enum class CacheKind : uint8_t { Hit = 0, Fill = 1, Alloc = 2, Evict = 3, WriteBack = 4, WriteBackByCodec = 5, Drop = 6 };
constexpr uint8_t kCacheWriteAccess = 0x80;  // cache.kind bit 7: the access that caused it was a write
constexpr uint8_t kCacheDirty = 0x40;        // cache.kind bit 6: an evicted line was dirty
enum class FeedbackKind : uint8_t { Sent = 0, Applied = 1, Stale = 2, TzSliceExact = 3 };
enum class CodecKind : uint8_t { Decompress = 0, Compress = 1, CompressOnEviction = 2 };
// tile.flags
constexpr uint8_t kTileReachedDepthUnit = 1, kTileWasClear = 2, kTileLoadedCompressed = 4, kTileStoredViaCodec = 8,
                  kTileSkipCompare = 16;
constexpr uint32_t kNone32 = 0xffffffffu;
constexpr uint64_t kNone64 = ~uint64_t(0);
constexpr uint16_t kModeClear = 0xff;  // mode column: the tile is cleared (no data)
constexpr uint64_t kBatchRows = 1u << 16;  // rows a table buffers before they go to the file

// One column of a table, buffered between batches.
struct ColumnBase {
    std::string name;
    const char* type;
    ColumnBase(std::string n, const char* t) : name(std::move(n)), type(t) {}
    virtual ~ColumnBase() = default;
    virtual const void* data() const = 0;
    virtual size_t bytes() const = 0;
    virtual void clear() = 0;
};
// A fixed buffer of one batch: the table flushes before it is full, so a
// push is one store (recording sits on every cache access).
template <class T>
struct Column : ColumnBase {
    std::unique_ptr<T[]> v{new T[kBatchRows]};
    size_t n = 0;
    Column(std::vector<ColumnBase*>& table, const char* name, const char* t) : ColumnBase(name, t) { table.push_back(this); }
    const void* data() const override { return v.get(); }
    size_t bytes() const override { return n * sizeof(T); }
    void clear() override { n = 0; }
    void push(T x) { v[n++] = x; }
};
using U8 = Column<uint8_t>;
using U16 = Column<uint16_t>;
using U32 = Column<uint32_t>;
using U64 = Column<uint64_t>;

struct Table {
    std::string name;
    std::vector<ColumnBase*> cols;
    uint64_t rows = 0, buffered = 0;
    nlohmann::json batches = nlohmann::json::array();
    explicit Table(std::string n) : name(std::move(n)) {}
};

}  // namespace rec

class FrameRecorder {
public:
    // Batches go to `path` as they fill; write_footer() completes the file.
    // The file is removed again unless commit() was called.
    FrameRecorder(const std::string& path, const MemoryMap& map, uint32_t samples_per_tile);
    ~FrameRecorder();
    FrameRecorder(const FrameRecorder&) = delete;
    FrameRecorder& operator=(const FrameRecorder&) = delete;

    static FrameRecorder* active() { return active_; }
    static void set_active(FrameRecorder* r) { active_ = r; }

    // Set up by the system top: which CacheBlock is which cache (0 depth,
    // 1 HiZ, 2 tile table), and the HiZ unit's coarse bounds of a tile now.
    void add_cache(const CacheBlock* c, int id) { caches_[id] = c; }
    void set_coarse_reader(std::function<CoarseEntry(uint32_t tile)> f) { coarse_ = std::move(f); }

    // ---- hooks ------------------------------------------------------------------
    // HiZ unit: a tile arrives (opens a tile-access row) / its decision is made.
    void hiz_begin(const TileTxn& t, const sc_core::sc_time& start);
    void hiz_end(CoarseDecision d, const sc_core::sc_time& done);
    // Depth unit: the tile's words before the test, then the whole access.
    void depth_words_before(const uint32_t* words, uint32_t n);
    void depth_tile(const TileTxn& t, const DepthTestResult& r, const TileHeader& before, const TileHeader& after,
                    const sc_core::sc_time& issue, const sc_core::sc_time& done, const uint8_t* need_read,
                    bool whole_tile_held, bool via_codec, const uint32_t* words);
    // Caches: `line_addr` is the line's address (any address inside it for hits).
    void cache(const CacheBlock* c, rec::CacheKind k, uint64_t line_addr, const sc_core::sc_time& t,
               const sc_core::sc_time& done, bool write_access = false, bool dirty = false);
    // Bus: one transaction, from its arrival at the bus to its completion.
    void bus(uint64_t addr, bool write, uint32_t bytes, const sc_core::sc_time& arrival, const sc_core::sc_time& start,
             const sc_core::sc_time& done);
    // Feedback: a message leaves the depth unit at `t` and reaches HiZ at `arrives`.
    void feedback_sent(const FeedbackMessage& m, const sc_core::sc_time& t, const sc_core::sc_time& arrives);
    // HiZ applies a message (or TZSLICE's exact update) to a tile's entry: begin
    // reads the entry before, end the entry after (Stale: dropped unapplied).
    void feedback_apply_begin(const FeedbackMessage& m, const sc_core::sc_time& t);
    void feedback_apply_end(rec::FeedbackKind k);
    // Codec: a tile decompressed or compressed, header before and after.
    void codec(rec::CodecKind k, uint32_t tile, const sc_core::sc_time& t, const sc_core::sc_time& done,
               const TileHeader& before, const TileHeader& after, bool ok);
    // The frame's end: accesses after it (the caches' flush) belong to no tile access.
    void frame_end() { current_ = rec::kNone32; }

    // After the frame, read back from memory: each tile's codec mode (0xff
    // clear), stored bytes and coarse interval (the `final` table, by tile index).
    void final_state(const std::vector<uint8_t>& modes, const std::vector<uint32_t>& stored_bytes,
                     const std::vector<CoarseEntry>& coarse);
    // Flushes the last batches and writes the footer (`meta` goes in as "frame").
    void write_footer(const nlohmann::json& meta);
    const std::string& path() const { return path_; }
    void commit() { committed_ = true; }

private:
    static FrameRecorder* active_;
    void row_done(rec::Table& t);
    void flush(rec::Table& t);
    uint16_t lines_of(const TileHeader& h) const;
    uint8_t mode_of(const TileHeader& h) const { return h.clear ? uint8_t(rec::kModeClear) : h.mode; }
    int cache_id(const CacheBlock* c) const {
        for (int i = 0; i < 3; ++i)
            if (caches_[i] == c) return i;
        return 3;
    }

    std::string path_;
    FILE* f_ = nullptr;
    uint64_t offset_ = 0;
    bool committed_ = false, finished_ = false;
    MemoryMap map_;
    uint32_t spt_, raw_lines_;
    const CacheBlock* caches_[3] = {nullptr, nullptr, nullptr};
    std::function<CoarseEntry(uint32_t)> coarse_;
    uint32_t current_ = rec::kNone32;  // the tile-access row now running
    uint64_t cur_buffered_ = 0;        // its index in the tile table's buffer
    std::vector<uint32_t> before_;
    uint64_t samples_rows_ = 0;

    rec::Table tile_{"tile"};
    rec::U32 t_tile{tile_.cols, "tile", "u32"}, t_triangle{tile_.cols, "triangle", "u32"}, t_draw{tile_.cols, "draw", "u32"};
    rec::U16 t_covered{tile_.cols, "covered", "u16"};
    rec::U32 t_tri_zmin{tile_.cols, "tri_zmin", "u32"}, t_tri_zmax{tile_.cols, "tri_zmax", "u32"};
    rec::U64 t_hiz_start{tile_.cols, "hiz_start", "u64"}, t_hiz_done{tile_.cols, "hiz_done", "u64"};
    rec::U8 t_decision{tile_.cols, "decision", "u8"};
    rec::U32 t_cb_min{tile_.cols, "coarse_before_min", "u32"}, t_cb_max{tile_.cols, "coarse_before_max", "u32"};
    rec::U32 t_ca_min{tile_.cols, "coarse_after_min", "u32"}, t_ca_max{tile_.cols, "coarse_after_max", "u32"};
    rec::U64 t_z_issue{tile_.cols, "z_issue", "u64"}, t_z_done{tile_.cols, "z_done", "u64"};
    rec::U16 t_tested{tile_.cols, "tested", "u16"}, t_passed{tile_.cols, "passed", "u16"}, t_written{tile_.cols, "written", "u16"};
    rec::U8 t_mode_before{tile_.cols, "mode_before", "u8"};
    rec::U16 t_lines_before{tile_.cols, "lines_before", "u16"};
    rec::U8 t_mode_after{tile_.cols, "mode_after", "u8"};
    rec::U16 t_lines_after{tile_.cols, "lines_after", "u16"};
    rec::U32 t_stored_bytes{tile_.cols, "stored_bytes", "u32"};
    rec::U8 t_flags{tile_.cols, "flags", "u8"};
    rec::U64 t_samples_begin{tile_.cols, "samples_begin", "u64"};
    rec::U16 t_samples_count{tile_.cols, "samples_count", "u16"};

    rec::Table samples_{"samples"};
    rec::U16 s_index{samples_.cols, "index", "u16"};
    rec::U32 s_word{samples_.cols, "word", "u32"};

    rec::Table cache_{"cache"};
    rec::U8 c_cache{cache_.cols, "cache", "u8"}, c_kind{cache_.cols, "kind", "u8"};
    rec::U32 c_line{cache_.cols, "addr64", "u32"};
    rec::U64 c_time{cache_.cols, "time", "u64"}, c_done{cache_.cols, "done", "u64"};
    rec::U32 c_access{cache_.cols, "access", "u32"};

    rec::Table bus_{"bus"};
    rec::U8 b_stream{bus_.cols, "stream", "u8"}, b_write{bus_.cols, "write", "u8"};
    rec::U16 b_bytes{bus_.cols, "bytes", "u16"};
    rec::U64 b_addr{bus_.cols, "addr", "u64"}, b_arrival{bus_.cols, "arrival", "u64"}, b_start{bus_.cols, "start", "u64"},
        b_done{bus_.cols, "done", "u64"};

    rec::Table feedback_{"feedback"};
    rec::U8 f_kind{feedback_.cols, "kind", "u8"};
    rec::U32 f_tile{feedback_.cols, "tile", "u32"}, f_triangle{feedback_.cols, "triangle", "u32"};
    rec::U32 f_zmin{feedback_.cols, "zmin", "u32"}, f_zmax{feedback_.cols, "zmax", "u32"};
    rec::U64 f_time{feedback_.cols, "time", "u64"}, f_arrives{feedback_.cols, "arrives", "u64"};
    rec::U32 f_cb_min{feedback_.cols, "coarse_before_min", "u32"}, f_cb_max{feedback_.cols, "coarse_before_max", "u32"};
    rec::U32 f_ca_min{feedback_.cols, "coarse_after_min", "u32"}, f_ca_max{feedback_.cols, "coarse_after_max", "u32"};
    rec::U32 f_access{feedback_.cols, "access", "u32"};
    FeedbackMessage pending_msg_{};
    uint64_t pending_time_ = 0;
    CoarseEntry pending_before_{};

    rec::Table codec_{"codec"};
    rec::U8 k_kind{codec_.cols, "kind", "u8"}, k_ok{codec_.cols, "ok", "u8"};
    rec::U32 k_tile{codec_.cols, "tile", "u32"};
    rec::U64 k_time{codec_.cols, "time", "u64"}, k_done{codec_.cols, "done", "u64"};
    rec::U8 k_mode_before{codec_.cols, "mode_before", "u8"};
    rec::U16 k_lines_before{codec_.cols, "lines_before", "u16"};
    rec::U8 k_mode_after{codec_.cols, "mode_after", "u8"};
    rec::U16 k_lines_after{codec_.cols, "lines_after", "u16"};
    rec::U32 k_access{codec_.cols, "access", "u32"};

    rec::Table final_{"final"};
    rec::U8 e_mode{final_.cols, "mode", "u8"};
    rec::U32 e_stored{final_.cols, "stored_bytes", "u32"};
    rec::U32 e_cmin{final_.cols, "coarse_min", "u32"}, e_cmax{final_.cols, "coarse_max", "u32"};
};

// Reads a record.bin back (the view and the tests): every table's columns,
// concatenated over batches. Malformed files throw InputError naming the file.
struct RecordLog {
    nlohmann::json footer;
    struct Col { std::string type; std::vector<uint8_t> bytes; };
    struct Tab { uint64_t rows = 0; std::map<std::string, Col> cols; };
    std::map<std::string, Tab> tables;

    static RecordLog read(const std::string& path);
    const nlohmann::json& frame() const { return footer.at("frame"); }
    uint64_t rows(const std::string& table) const;
    // The column's values widened to 64 bits (checks the name exists).
    std::vector<uint64_t> u64(const std::string& table, const std::string& col) const;
    // Raw typed view of a column; its stored type must be T's (u8/u16/u32/u64).
    template <class T>
    const T* col(const std::string& table, const std::string& name) const {
        const Col& c = column(table, name);
        if (c.bytes.size() != rows(table) * sizeof(T)) throw std::logic_error("record column " + table + "." + name + " is not " + std::to_string(8 * sizeof(T)) + "-bit");
        return reinterpret_cast<const T*>(c.bytes.data());
    }
    const Col& column(const std::string& table, const std::string& name) const;
};

}  // namespace stochz
