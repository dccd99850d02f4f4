#include "tlm/record.h"

#include <cstring>
#include <fstream>

#include "rtl_models/errors.h"
#include "rtl_models/raster_core.h"

namespace stochz {

using namespace sc_core;
using namespace rec;

FrameRecorder* FrameRecorder::active_ = nullptr;

namespace {
constexpr char kMagic[8] = {'S', 'T', 'O', 'C', 'H', 'Z', 'R', 'C'};
constexpr uint32_t kVersion = 1;
}  // namespace

FrameRecorder::FrameRecorder(const std::string& path, const MemoryMap& map, uint32_t samples_per_tile)
    : path_(path), map_(map), spt_(samples_per_tile), raw_lines_(samples_per_tile * 4 / 64),
      before_(samples_per_tile) {
    f_ = std::fopen(path.c_str(), "wb");
    if (!f_) throw std::runtime_error("cannot write " + path);
    uint8_t head[16] = {};
    std::memcpy(head, kMagic, 8);
    std::memcpy(head + 8, &kVersion, 4);
    if (std::fwrite(head, 1, 16, f_) != 16) throw std::runtime_error("cannot write " + path);
    offset_ = 16;
}

FrameRecorder::~FrameRecorder() {
    if (active_ == this) active_ = nullptr;
    if (f_) std::fclose(f_);
    if (!committed_) std::remove(path_.c_str());
}

void FrameRecorder::flush(Table& t) {
    if (!t.buffered) return;
    nlohmann::json offsets = nlohmann::json::array();
    static const uint8_t zeros[8] = {};
    for (ColumnBase* c : t.cols) {
        const size_t n = c->bytes();
        if (n && std::fwrite(c->data(), 1, n, f_) != n) throw std::runtime_error("cannot write " + path_);
        offsets.push_back(offset_);
        offset_ += n;
        const size_t pad = (8 - offset_ % 8) % 8;  // every column starts 8-byte aligned
        if (pad && std::fwrite(zeros, 1, pad, f_) != pad) throw std::runtime_error("cannot write " + path_);
        offset_ += pad;
        c->clear();
    }
    t.batches.push_back({{"rows", t.buffered}, {"offsets", offsets}});
    t.buffered = 0;
}

void FrameRecorder::row_done(Table& t) {
    ++t.rows;
    if (++t.buffered >= kBatchRows) flush(t);
}

uint16_t FrameRecorder::lines_of(const TileHeader& h) const {
    if (h.clear) return 0;
    return h.mode == kCodecModeRaw ? uint16_t(raw_lines_) : uint16_t(h.lines);
}

void FrameRecorder::hiz_begin(const TileTxn& t, const sc_time& start) {
    if (tile_.buffered >= kBatchRows) flush(tile_);  // the running row stays in the buffer until the next one
    const CoarseEntry b = coarse_ ? coarse_(t.tile_index) : CoarseEntry{0, 0};
    current_ = uint32_t(tile_.rows);
    cur_buffered_ = tile_.buffered;
    t_tile.push(t.tile_index);
    t_triangle.push(t.triangle_id);
    t_draw.push(t.setup->draw);
    t_covered.push(uint16_t(t.cov->covered));
    t_tri_zmin.push(t.cov->zmin_key);
    t_tri_zmax.push(t.cov->zmax_key);
    t_hiz_start.push(start.value());
    t_hiz_done.push(start.value());
    t_decision.push(uint8_t(CoarseDecision::Ambiguous));
    t_cb_min.push(b.zmin_key);
    t_cb_max.push(b.zmax_key);
    t_ca_min.push(b.zmin_key);
    t_ca_max.push(b.zmax_key);
    t_z_issue.push(kNone64);
    t_z_done.push(kNone64);
    t_tested.push(0);
    t_passed.push(0);
    t_written.push(0);
    t_mode_before.push(0);
    t_lines_before.push(0);
    t_mode_after.push(0);
    t_lines_after.push(0);
    t_stored_bytes.push(0);
    t_flags.push(0);
    t_samples_begin.push(samples_rows_);
    t_samples_count.push(0);
    ++tile_.rows;
    ++tile_.buffered;
}

void FrameRecorder::hiz_end(CoarseDecision d, const sc_time& done) {
    const size_t i = cur_buffered_;
    const CoarseEntry a = coarse_ ? coarse_(t_tile.v[i]) : CoarseEntry{0, 0};
    t_decision.v[i] = uint8_t(d);
    t_hiz_done.v[i] = done.value();
    t_ca_min.v[i] = a.zmin_key;
    t_ca_max.v[i] = a.zmax_key;
}

void FrameRecorder::depth_words_before(const uint32_t* words, uint32_t n) { std::memcpy(before_.data(), words, size_t(n) * 4); }

void FrameRecorder::depth_tile(const TileTxn& t, const DepthTestResult& r, const TileHeader& before,
                               const TileHeader& after, const sc_time& issue, const sc_time& done,
                               const uint8_t* need_read, bool whole, bool via_codec, const uint32_t* words) {
    const size_t i = cur_buffered_;
    t_z_issue.v[i] = issue.value();
    t_z_done.v[i] = done.value();
    t_tested.v[i] = uint16_t(r.tested);
    t_passed.v[i] = uint16_t(r.passed);
    t_written.v[i] = uint16_t(r.written);
    t_mode_before.v[i] = mode_of(before);
    t_lines_before.v[i] = lines_of(before);
    t_mode_after.v[i] = mode_of(after);
    t_lines_after.v[i] = lines_of(after);
    t_stored_bytes.v[i] = uint32_t(lines_of(after)) * 64;
    uint8_t fl = kTileReachedDepthUnit;
    if (before.clear) fl |= kTileWasClear;
    if (!before.clear && before.mode != kCodecModeRaw && whole) fl |= kTileLoadedCompressed;
    if (via_codec) fl |= kTileStoredViaCodec;
    if (t.decision == CoarseDecision::Pass) fl |= kTileSkipCompare;
    t_flags.v[i] = fl;
    // The samples this access stored: in a line it held (read, cleared or
    // decompressed) those whose word changed; in a line it wrote without
    // reading (HiZ proved every covered sample passes) every covered sample.
    t_samples_begin.v[i] = samples_rows_;
    uint32_t count = 0;
    if (r.written) {
        const TileCoverage& cov = *t.cov;
        for (uint32_t wi = 0; wi < (spt_ + 63) / 64; ++wi)
            for (uint64_t bits = cov.mask.w[wi]; bits; bits &= bits - 1) {
                const uint32_t s = wi * 64 + uint32_t(__builtin_ctzll(bits));
                const bool held = whole || need_read[s / 16];
                if (held ? words[s] == before_[s] : !t.setup->state.depth_write) continue;
                s_index.push(uint16_t(s));
                s_word.push(words[s]);
                ++samples_rows_;
                ++count;
                row_done(samples_);
            }
    }
    t_samples_count.v[i] = uint16_t(count);
}

void FrameRecorder::cache(const CacheBlock* c, CacheKind k, uint64_t line_addr, const sc_time& t, const sc_time& done,
                          bool write_access, bool dirty) {
    c_cache.push(uint8_t(cache_id(c)));
    c_kind.push(uint8_t(uint8_t(k) | (write_access ? kCacheWriteAccess : 0) | (dirty ? kCacheDirty : 0)));
    c_line.push(uint32_t(line_addr / 64));
    c_time.push(t.value());
    c_done.push(done.value());
    c_access.push(current_);
    row_done(cache_);
}

void FrameRecorder::bus(uint64_t addr, bool write, uint32_t bytes, const sc_time& arrival, const sc_time& start,
                        const sc_time& done) {
    b_stream.push(uint8_t(map_.stream_of(addr)));
    b_write.push(write ? 1 : 0);
    b_bytes.push(uint16_t(bytes));
    b_addr.push(addr);
    b_arrival.push(arrival.value());
    b_start.push(start.value());
    b_done.push(done.value());
    row_done(bus_);
}

void FrameRecorder::feedback_sent(const FeedbackMessage& m, const sc_time& t, const sc_time& arrives) {
    f_kind.push(uint8_t(FeedbackKind::Sent));
    f_tile.push(m.tile_index);
    f_triangle.push(m.triangle_id);
    f_zmin.push(m.zmin_key);
    f_zmax.push(m.zmax_key);
    f_time.push(t.value());
    f_arrives.push(arrives.value());
    for (U32* c : {&f_cb_min, &f_cb_max, &f_ca_min, &f_ca_max}) c->push(0);
    f_access.push(current_);
    row_done(feedback_);
}

void FrameRecorder::feedback_apply_begin(const FeedbackMessage& m, const sc_time& t) {
    pending_msg_ = m;
    pending_time_ = t.value();
    pending_before_ = coarse_ ? coarse_(m.tile_index) : CoarseEntry{0, 0};
}

void FrameRecorder::feedback_apply_end(FeedbackKind k) {
    const CoarseEntry a = coarse_ ? coarse_(pending_msg_.tile_index) : CoarseEntry{0, 0};
    f_kind.push(uint8_t(k));
    f_tile.push(pending_msg_.tile_index);
    f_triangle.push(pending_msg_.triangle_id);
    f_zmin.push(pending_msg_.zmin_key);
    f_zmax.push(pending_msg_.zmax_key);
    f_time.push(pending_time_);
    f_arrives.push(pending_time_);
    f_cb_min.push(pending_before_.zmin_key);
    f_cb_max.push(pending_before_.zmax_key);
    f_ca_min.push(a.zmin_key);
    f_ca_max.push(a.zmax_key);
    f_access.push(current_);
    row_done(feedback_);
}

void FrameRecorder::codec(CodecKind k, uint32_t tile, const sc_time& t, const sc_time& done, const TileHeader& before,
                          const TileHeader& after, bool ok) {
    k_kind.push(uint8_t(k));
    k_ok.push(ok ? 1 : 0);
    k_tile.push(tile);
    k_time.push(t.value());
    k_done.push(done.value());
    k_mode_before.push(mode_of(before));
    k_lines_before.push(lines_of(before));
    k_mode_after.push(mode_of(after));
    k_lines_after.push(lines_of(after));
    k_access.push(current_);
    row_done(codec_);
}

void FrameRecorder::final_state(const std::vector<uint8_t>& modes, const std::vector<uint32_t>& stored,
                                const std::vector<CoarseEntry>& coarse) {
    for (size_t i = 0; i < map_.tile_count; ++i) {
        e_mode.push(i < modes.size() ? modes[i] : uint8_t(kModeClear));
        e_stored.push(i < stored.size() ? stored[i] : 0);
        e_cmin.push(i < coarse.size() ? coarse[i].zmin_key : 0);
        e_cmax.push(i < coarse.size() ? coarse[i].zmax_key : 0);
        row_done(final_);
    }
}

void FrameRecorder::write_footer(const nlohmann::json& meta) {
    if (finished_) return;
    finished_ = true;
    nlohmann::json tables = nlohmann::json::object();
    for (Table* t : {&tile_, &samples_, &cache_, &bus_, &feedback_, &codec_, &final_}) {
        flush(*t);
        nlohmann::json cols = nlohmann::json::array();
        for (ColumnBase* c : t->cols) cols.push_back({{"name", c->name}, {"type", c->type}});
        tables[t->name] = {{"rows", t->rows}, {"columns", cols}, {"batches", t->batches}};
    }
    nlohmann::json footer = {
        {"format", "stochz record"},
        {"version", kVersion},
        {"time_unit_ps", sc_get_time_resolution().to_seconds() * 1e12},
        {"frame", meta},
        {"tables", tables},
        {"enums",
         {{"cache.cache", {"depth", "hiz", "tile_table"}},
          {"cache.kind", {"hit", "fill", "alloc", "evict", "write_back", "write_back_by_codec", "drop"}},
          {"cache.kind_bits", {{"write_access", kCacheWriteAccess}, {"dirty", kCacheDirty}, {"kind_mask", 0x3f}}},
          {"bus.stream", {"depth", "hiz", "tile_table"}},
          {"tile.decision", {"ambiguous", "pass", "cull"}},
          {"tile.flags",
           {{"reached_depth_unit", kTileReachedDepthUnit}, {"was_clear", kTileWasClear},
            {"loaded_compressed", kTileLoadedCompressed}, {"stored_via_codec", kTileStoredViaCodec},
            {"skip_compare", kTileSkipCompare}}},
          {"feedback.kind", {"sent", "applied", "stale", "tzslice_exact"}},
          {"codec.kind", {"decompress", "compress", "compress_on_eviction"}},
          {"mode_clear", kModeClear},
          {"none32", kNone32},
          {"none64", std::to_string(kNone64)}}}};
    const std::string text = footer.dump();
    const uint64_t footer_offset = offset_, footer_bytes = text.size();
    uint8_t trailer[24];
    std::memcpy(trailer, &footer_offset, 8);
    std::memcpy(trailer + 8, &footer_bytes, 8);
    std::memcpy(trailer + 16, kMagic, 8);
    if (std::fwrite(text.data(), 1, text.size(), f_) != text.size() || std::fwrite(trailer, 1, 24, f_) != 24 ||
        std::fclose(f_) != 0) {
        f_ = nullptr;
        throw std::runtime_error("cannot write " + path_);
    }
    f_ = nullptr;
}

// ---- reader ---------------------------------------------------------------------

namespace {
size_t type_bytes(const std::string& t) {
    if (t == "u8") return 1;
    if (t == "u16") return 2;
    if (t == "u32") return 4;
    if (t == "u64") return 8;
    return 0;
}
}  // namespace

RecordLog RecordLog::read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw input_error(path, "", "cannot read the record (run with --record first)");
    in.seekg(0, std::ios::end);
    const uint64_t size = uint64_t(in.tellg());
    auto bad = [&](const std::string& what) { return input_error(path, "record", what); };
    if (size < 40) throw bad("too short to be a stochz record");
    char head[16];
    in.seekg(0);
    in.read(head, 16);
    uint32_t version;
    std::memcpy(&version, head + 8, 4);
    if (std::memcmp(head, kMagic, 8) != 0) throw bad("not a stochz record (bad magic)");
    if (version != kVersion) throw bad("version " + std::to_string(version) + " (this stochz reads " + std::to_string(kVersion) + ")");
    char trailer[24];
    in.seekg(std::streamoff(size - 24));
    in.read(trailer, 24);
    uint64_t foff, fbytes;
    std::memcpy(&foff, trailer, 8);
    std::memcpy(&fbytes, trailer + 8, 8);
    if (std::memcmp(trailer + 16, kMagic, 8) != 0 || foff < 16 || fbytes > size || foff + fbytes + 24 != size)
        throw bad("truncated or corrupt (trailer)");
    std::string text(fbytes, '\0');
    in.seekg(std::streamoff(foff));
    in.read(text.data(), std::streamsize(fbytes));
    RecordLog log;
    try {
        log.footer = nlohmann::json::parse(text);
        for (auto& [name, t] : log.footer.at("tables").items()) {
            Tab& tab = log.tables[name];
            tab.rows = t.at("rows").get<uint64_t>();
            const auto& cols = t.at("columns");
            for (const auto& c : cols) {
                Col& col = tab.cols[c.at("name").get<std::string>()];
                col.type = c.at("type").get<std::string>();
                if (!type_bytes(col.type)) throw bad("column " + name + "." + c.at("name").get<std::string>() + " has unknown type " + col.type);
                col.bytes.reserve(size_t(tab.rows * type_bytes(col.type)));
            }
            uint64_t rows = 0;
            for (const auto& b : t.at("batches")) {
                const uint64_t n = b.at("rows").get<uint64_t>();
                const auto& offs = b.at("offsets");
                if (offs.size() != cols.size()) throw bad("table " + name + ": a batch has the wrong column count");
                for (size_t k = 0; k < cols.size(); ++k) {
                    Col& col = tab.cols[cols[k].at("name").get<std::string>()];
                    const uint64_t off = offs[k].get<uint64_t>(), len = n * type_bytes(col.type);
                    if (off < 16 || off + len > foff) throw bad("table " + name + ": a batch lies outside the file");
                    const size_t at = col.bytes.size();
                    col.bytes.resize(at + size_t(len));
                    in.seekg(std::streamoff(off));
                    in.read(reinterpret_cast<char*>(col.bytes.data() + at), std::streamsize(len));
                }
                rows += n;
            }
            if (rows != tab.rows) throw bad("table " + name + ": batches hold " + std::to_string(rows) + " rows, footer says " + std::to_string(tab.rows));
        }
        (void)log.footer.at("frame");
    } catch (const nlohmann::json::exception& e) {
        throw bad(std::string("malformed footer: ") + e.what());
    }
    if (!in) throw bad("truncated (read past the end)");
    return log;
}

uint64_t RecordLog::rows(const std::string& table) const {
    auto it = tables.find(table);
    if (it == tables.end()) throw std::logic_error("record has no table " + table);
    return it->second.rows;
}

const RecordLog::Col& RecordLog::column(const std::string& table, const std::string& name) const {
    auto it = tables.find(table);
    if (it == tables.end()) throw std::logic_error("record has no table " + table);
    auto c = it->second.cols.find(name);
    if (c == it->second.cols.end()) throw std::logic_error("record has no column " + table + "." + name);
    return c->second;
}

std::vector<uint64_t> RecordLog::u64(const std::string& table, const std::string& name) const {
    const Col& c = column(table, name);
    const size_t n = size_t(rows(table)), w = type_bytes(c.type);
    std::vector<uint64_t> out(n);
    for (size_t i = 0; i < n; ++i) {
        uint64_t v = 0;
        std::memcpy(&v, c.bytes.data() + i * w, w);  // little-endian
        out[i] = v;
    }
    return out;
}

}  // namespace stochz
