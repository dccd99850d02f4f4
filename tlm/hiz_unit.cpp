#include "tlm/hiz_unit.h"

#include <algorithm>

#include <cstring>

#include "rtl_models/codec.h"
#include "tlm/line_access.h"
#include "tlm/at_pipeline.h"
#include "tlm/trace.h"

namespace stochz {

using namespace sc_core;

namespace {
bool same_entry(const ZMaskEntry& a, const ZMaskEntry& b) {
    if (a.dir != b.dir || a.single != b.single || a.sel0 != b.sel0 || (a.n_layers > 2 && a.sel1 != b.sel1)) return false;
    for (int i = 0; i < a.n_layers; ++i)
        if (a.layer[i] != b.layer[i]) return false;
    return true;
}
}  // namespace


HizUnit::HizUnit(sc_module_name name, const Config& cfg, const MemoryMap& map)
    : sc_module(name), tiles_in("tiles_in"), tiles_out("tiles_out"), feedback_in("feedback_in"),
      to_cache("to_cache"), enabled_(cfg.hiz.algorithm != "none"), zmask_(cfg.hiz.algorithm == "zmask"),
      zn_(int(cfg.hiz.zmask_samples)), zl_(int(cfg.hiz.zmask_layers)),
      zbytes_(zmask_entry_bytes(int(cfg.hiz.zmask_samples), int(cfg.hiz.zmask_layers))), timed_(cfg.lt()),
      format_(cfg.depth.format),
      samples_per_tile_(cfg.raster.tile_width * cfg.raster.tile_height * cfg.tile_samples()), map_(map),
      latency_(cycles(cfg.hiz.latency_cycles, cfg.timing.clock_mhz)),
      pipe_(cfg.raster.fifo_depth, cfg.hiz.latency_cycles + 1, cycles(1, cfg.timing.clock_mhz)) {
    culls_per_tile_.assign(map.tile_count, 0);
    feedback_ = cfg.hiz.algorithm == "instant_feedback" || cfg.hiz.algorithm == "feedback";
    oracle_ = cfg.hiz.algorithm == "oracle";
    instant_ = cfg.hiz.algorithm == "instant_feedback" || !cfg.timed();
    delay_tiles_ = cfg.hiz.feedback_delay_tiles;
    if (feedback_) last_raise_.assign(map.tile_count, 0);
    packed_ = cfg.hiz.algorithm == "packed_zmask";
    if (packed_) {  // ZMASK's path with 128-sample two-layer tiles, 16 B each in memory
        zmask_ = true;
        zn_ = kPackedSamples;
        zl_ = 2;
        zbytes_ = kPackedTileBytes;
        const uint64_t n = map.tile_count * (samples_per_tile_ / kPackedSamples);
        shadow_.resize((n + kPackedTilesPerLine - 1) / kPackedTilesPerLine * kPackedTilesPerLine);
    }
    tz_ = cfg.hiz.algorithm == "tzslice";
    if (tz_) {
        tz_layout_ = TzSliceLayout{int(cfg.raster.tile_width), int(cfg.raster.tile_height), int(cfg.tile_samples())};
        tz_cov_.covered.assign(size_t(tz_layout_.slices()), 0);
        tz_cov_.per_slice = 16;
        tz_slice_of_.resize(samples_per_tile_);
        for (uint32_t i = 0; i < samples_per_tile_; ++i) tz_slice_of_[i] = tz_layout_.slice_of(int(i));
    }
    if (zmask_) {
        sub_cov_.resize(samples_per_tile_ / uint32_t(zn_));
        sub_entry_.resize(samples_per_tile_ / uint32_t(zn_));
        sub_upd_.resize(samples_per_tile_ / uint32_t(zn_));
    }
    if (timed_ && TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
    tiles_in.on_receive([this](TileTxn& t, sc_time& d) { on_tile(t, d); });
    feedback_in.on_receive([this](FeedbackTxn& f, sc_time& d) { on_feedback(f, d); });
}

sc_time HizUnit::line_access(tlm::tlm_command cmd, uint64_t addr, uint8_t* data, const sc_time& at) {
    // AT: a coarse write goes out once the reads before it are back (read-modify-write).
    if (at_ && cmd == tlm::TLM_WRITE_COMMAND) AtRecorder::active()->barrier();
    return stochz::line_access(to_cache, gp_, cmd, addr, data, at, timed_, name());
}

void HizUnit::on_tile(TileTxn& t, sc_time& delay) {
    AtRecorder* rec = at_ ? AtRecorder::active() : nullptr;
    AtJob* job = nullptr;
    if (rec) {  // AT: called by the stage as the tile issues; the test runs now
        job = at_->issuing_job();
        job->tile = t.tile_index;
        job->triangle_id = t.triangle_id;
        rec->swap(job);
        rec->last_depth_job = nullptr;
    }
    const sc_time now = sc_time_stamp();
    const sc_time arrival = now + delay;
    const sc_time accepted = timed_ ? pipe_.accept(arrival) : now;
    sc_time at = timed_ ? pipe_.issue(accepted) : now;
    const sc_time started = at;
    const uint64_t seen = tested_++;  // tiles that passed HiZ before this one
    CoarseDecision dec = CoarseDecision::Ambiguous;
    if (feedback_ && (!instant_ || delay_tiles_)) drain_feedback(at, seen);
    if (oracle_) {
        dec = oracle_tile(t);
    } else if (tz_) {
        dec = tzslice_tile(t, at);
    } else if (zmask_) {
        dec = zmask_tile(t, at);
    } else if (enabled_) {
        uint64_t a = map_.hiz_addr(t.tile_index);
        uint64_t line = a - a % kLineBytes;
        uint8_t buf[kLineBytes];
        at = line_access(tlm::TLM_READ_COMMAND, line, buf, at);
        CoarseEntry e;
        std::memcpy(&e.zmin_key, buf + (a - line), 4);
        std::memcpy(&e.zmax_key, buf + (a - line) + 4, 4);
        const TriangleSetup& s = *t.setup;
        const TileCoverage& c0 = *t.cov;
        // Fragment shader render state (shader_core.h): bounds and coverage HiZ may trust.
        const HizTileView c = hiz_view(rules_of(t), format_, c0.zmin_key, c0.zmax_key, c0.full);
        dec = coarse_test(s.state.compare, e, c.zmin_key, c.zmax_key);
        if (dec != CoarseDecision::Cull) {
            if (feedback_ && s.state.depth_write) {
                CompareFunc f = s.state.compare;
                if (f == CompareFunc::Greater || f == CompareFunc::GreaterEqual || f == CompareFunc::Always ||
                    f == CompareFunc::NotEqual)
                    last_raise_[t.tile_index] = t.triangle_id + 1;
            }
            CoarseEntry u = e;
            forward_update(s.state.compare, s.state.depth_write, u, c.zmin_key, c.zmax_key, c.full);
            if (u.zmin_key != e.zmin_key || u.zmax_key != e.zmax_key) {
                ++updates_;
                std::memcpy(buf + (a - line), &u.zmin_key, 4);
                std::memcpy(buf + (a - line) + 4, &u.zmax_key, 4);
                line_access(tlm::TLM_WRITE_COMMAND, line, buf, at);
            }
        }
    }
    if (timed_) at += zcore_ && zmask_ ? zcore_time_ : latency_;  // hiz.core=rtl: the RTL's own cycles
    else if (rec) rec->barrier(AtResource::None, latency_);
    dec = legal_decision(rules_of(t), dec);  // fragment shader: no cull with side effects / depth output
    t.decision = dec;
    if (trace_ >= 0) TraceRecorder::active()->complete(trace_, decision_name(dec), started, at, t.tile_index);
    if (log_) log_->push_back({t.triangle_id, t.tile_index, dec});
    switch (dec) {
        case CoarseDecision::Cull:
            ++culled_;
            ++culls_per_tile_[t.tile_index];
            culled_16_ += double(samples_per_tile_) / 16.0;
            break;
        case CoarseDecision::Pass: ++passed_; break;
        default: ++ambiguous_; break;
    }
    sc_time done = at;
    if (dec != CoarseDecision::Cull) {
        sc_time d = timed_ ? at - now : SC_ZERO_TIME;
        if (feedback_) sent_[(uint64_t(t.triangle_id) << 32) | t.tile_index] = {seen, at};
        tiles_out.send(t, d);
        done = now + d;
        // The depth unit has tested (and written) the tile when send returns
        // (posted LT transport runs it in this call): TZSLICE's instant feedback.
        if (tz_) tzslice_after(t, at);
    }
    if (timed_) pipe_.retire(done);
    delay = timed_ ? accepted - now : SC_ZERO_TIME;
    if (rec) {
        rec->swap(nullptr);
        at_->launch(job);
    }
}

// ZMASK: the depth tile holds samples_per_tile / N ZMASK tiles of N samples,
// each an entry of zmask_entry_bytes in the coarse buffer. Every ZMASK tile the
// triangle covers is tested (Listing 1); the depth tile is culled only when all
// of them are, and passes only when all of them do. The triangle's tile bounds
// bound its samples in every ZMASK tile, so the update (Listings 3-4) uses them.
CoarseDecision HizUnit::zmask_tile(const TileTxn& t, sc_time& at) {
    const TriangleSetup& s = *t.setup;
    const TileCoverage& c = *t.cov;
    const int N = zn_, K = int(samples_per_tile_) / N;
    const HizRules rules = rules_of(t);  // fragment shader render state (shader_core.h)
    const HizTileView v = hiz_view(rules, format_, c.zmin_key, c.zmax_key, c.full);
    bool all_cull = true, all_pass = true, any = false;
    sc_time ready = at;
    zcore_time_ = SC_ZERO_TIME;
    for (int k = 0; k < K; ++k) {
        ZMaskSamples m;
        for (int i = 0; i < N; ++i)
            if (c.mask.test(k * N + i)) m.set(size_t(i));
        sub_cov_[size_t(k)] = m;
        if (m.none()) continue;
        any = true;
        sub_entry_[size_t(k)] = load_sub(t.tile_index, k, ready, at);
        CoarseDecision d;
        if (zcore_) {  // hiz.core=rtl: test and update in one operation of the core
            zcore_time_ += zcore_->run(s.state.compare, s.state.depth_write, rules.full_cover_update, sub_entry_[size_t(k)],
                                       m, v.zmin_key, v.zmax_key, d, sub_upd_[size_t(k)]);
        } else {
            d = zmask_coarse_test(s.state.compare, sub_entry_[size_t(k)], m, v.zmin_key, v.zmax_key).decision;
        }
        all_cull = all_cull && d == CoarseDecision::Cull;
        all_pass = all_pass && d == CoarseDecision::Pass;
    }
    at = ready;
    if (!any || all_cull) return CoarseDecision::Cull;
    for (int k = 0; k < K; ++k) {
        if (sub_cov_[size_t(k)].none()) continue;
        ZMaskEntry u = sub_entry_[size_t(k)];
        if (zcore_) u = sub_upd_[size_t(k)];
        else zmask_update_rules(rules, s.state.compare, s.state.depth_write, u, sub_cov_[size_t(k)], v.zmin_key,
                                v.zmax_key);
        direction_switches_ += u.dir != sub_entry_[size_t(k)].dir;
        if (same_entry(u, sub_entry_[size_t(k)])) continue;
        ++updates_;
        store_sub(t.tile_index, k, u, at);
    }
    return all_pass ? CoarseDecision::Pass : CoarseDecision::Ambiguous;
}

// ZMASK: the entry as stored. PACKED ZMASK: the plain entry the HiZ cache
// holds; on a line miss the four tiles of the line are decoded from memory.
ZMaskEntry HizUnit::load_sub(uint32_t tile, int k, sc_time& ready, const sc_time& at) {
    const uint64_t a = sub_addr(tile, k), line = a - a % kLineBytes;
    const bool held = packed_ && resident_ && resident_(line);
    uint8_t buf[kLineBytes];
    ready = max_t(ready, line_access(tlm::TLM_READ_COMMAND, line, buf, at));
    if (!packed_) return zmask_load(buf + (a - line), zn_, zl_);
    const uint64_t first = (line - map_.hiz_base) / kPackedTileBytes;
    if (!held) {
        ++packed_line_decodes_;
        for (int j = 0; j < kPackedTilesPerLine; ++j)
            shadow_[first + uint64_t(j)] = packed_decode(format_, buf + j * kPackedTileBytes);
    }
    return shadow_[(a - map_.hiz_base) / kPackedTileBytes];
}

// Read-modify-write of the entry's line. PACKED ZMASK keeps the plain entry
// and puts the packed form in the cache line, which is what an eviction
// writes to memory.
void HizUnit::store_sub(uint32_t tile, int k, const ZMaskEntry& e, const sc_time& at) {
    const uint64_t a = sub_addr(tile, k), line = a - a % kLineBytes;
    uint8_t buf[kLineBytes];
    line_access(tlm::TLM_READ_COMMAND, line, buf, at);  // the other entries of the line
    if (packed_) {
        shadow_[(a - map_.hiz_base) / kPackedTileBytes] = e;
        int forced = packed_encode(format_, e, buf + (a - line));
        if (forced) { ++packed_forced_writes_; packed_forced_blocks_ += uint64_t(forced); }
    } else {
        zmask_store(e, buf + (a - line));
    }
    line_access(tlm::TLM_WRITE_COMMAND, line, buf, at);
}

// ---- TZSLICE -----------------------------------------------------------------

TzSliceEntry HizUnit::tz_read(uint32_t tile, sc_time& at) {
    const uint64_t a = map_.hiz_addr(tile), bytes = tz_layout_.bytes();
    std::vector<uint8_t> raw(static_cast<size_t>(bytes));
    sc_time ready = at;
    for (uint64_t line = a - a % kLineBytes; line < a + bytes; line += kLineBytes) {
        uint8_t buf[kLineBytes];
        ready = max_t(ready, line_access(tlm::TLM_READ_COMMAND, line, buf, at));
        const uint64_t lo = std::max(line, a), hi = std::min(line + kLineBytes, a + bytes);
        std::memcpy(raw.data() + (lo - a), buf + (lo - line), size_t(hi - lo));
    }
    at = ready;
    return tzslice_load(tz_layout_, raw.data());
}

void HizUnit::tz_write(uint32_t tile, const TzSliceEntry& e, const sc_time& at) {
    const uint64_t a = map_.hiz_addr(tile), bytes = tz_layout_.bytes();
    std::vector<uint8_t> raw(static_cast<size_t>(bytes));
    tzslice_store(e, raw.data());
    for (uint64_t line = a - a % kLineBytes; line < a + bytes; line += kLineBytes) {
        uint8_t buf[kLineBytes];
        const uint64_t lo = std::max(line, a), hi = std::min(line + kLineBytes, a + bytes);
        if (hi - lo < kLineBytes) line_access(tlm::TLM_READ_COMMAND, line, buf, at);  // other tiles' slices
        std::memcpy(buf + (lo - line), raw.data() + (lo - a), size_t(hi - lo));
        line_access(tlm::TLM_WRITE_COMMAND, line, buf, at);
    }
}

// The triangle's covered samples pick the slices (and so the time strata)
// it is tested against; [zmin, zmax] is the rasterizer's bound over the
// covered samples of the whole tile (it gives no per-time-bucket bounds).
CoarseDecision HizUnit::tzslice_tile(const TileTxn& t, sc_time& at) {
    const TriangleSetup& s = *t.setup;
    const TileCoverage& c = *t.cov;
    std::fill(tz_cov_.covered.begin(), tz_cov_.covered.end(), uint16_t(0));
    for (uint32_t i = 0; i < samples_per_tile_; ++i)
        if (c.mask.test(int(i))) ++tz_cov_.covered[size_t(tz_slice_of_[i])];
    // Fragment shader render state (shader_core.h): with depth output the
    // bounds are the format's range; with discard no slice counts as fully
    // covered (a discarded sample keeps its old value).
    const HizRules rules = rules_of(t);
    const HizTileView v = hiz_view(rules, format_, c.zmin_key, c.zmax_key, c.full);
    TzSliceEntry e = tz_read(t.tile_index, at);
    CoarseDecision dec = tzslice_test(s.state.compare, e, tz_cov_, v.zmin_key, v.zmax_key);
    if (dec == CoarseDecision::Cull) return dec;
    if (!rules.full_cover_update)
        for (auto& n : tz_cov_.covered) n = std::min<uint16_t>(n, uint16_t(tz_cov_.per_slice - 1));
    TzSliceEntry u = e;
    tzslice_forward_update(s.state.compare, s.state.depth_write, u, tz_cov_, v.zmin_key, v.zmax_key);
    direction_switches_ += u.dir != e.dir;
    if (u.dir != e.dir || u.bound != e.bound) {
        ++updates_;
        tz_write(t.tile_index, u, at);
    }
    return dec;
}

// Instant feedback (Paper IV: TZSLICE is updated as INSTANT FEEDBACK): the
// exact bound of every slice right after the depth test, read-modify-write
// of the entry through the HiZ cache.
void HizUnit::tzslice_after(const TileTxn& t, const sc_time& at) {
    if (!t.setup->state.depth_write) return;
    read_tile_keys(t, oracle_words_);
    sc_time a = at;
    TzSliceEntry e = tz_read(t.tile_index, a);
    TzSliceEntry u = e;
    tzslice_feedback(tz_layout_, u, oracle_words_.data());
    ++feedback_applied_;
    if (u.bound != e.bound) {
        ++tz_feedback_tightened_;
        tz_write(t.tile_index, u, a);
    }
}

// Order keys of the tile's stored samples now (debug view of the depth buffer).
void HizUnit::read_tile_keys(const TileTxn& t, std::vector<uint32_t>& keys) {
    if (!oracle_read_) SC_REPORT_FATAL(name(), "TZSLICE feedback needs a view of the depth buffer (set_oracle)");
    const int spt = int(samples_per_tile_);
    keys.resize(size_t(spt));
    if (tile_cleared_ && tile_cleared_(t.tile_index)) {
        std::fill(keys.begin(), keys.end(), depth_key(format_, clear_word(format_)));
        return;
    }
    for (int l = 0; l < spt * 4 / int(kLineBytes); ++l)
        oracle_read_(map_.tile_addr(t.tile_index) + uint64_t(l) * kLineBytes,
                     reinterpret_cast<uint8_t*>(&keys[size_t(l) * kLineBytes / 4]));
    for (auto& w : keys) w = depth_key(format_, w);
}

// ---- coarse buffer layout (for the system top) ---------------------------------

uint64_t HizUnit::coarse_bytes_per_tile(const Config& cfg) {
    const uint64_t spt = uint64_t(cfg.raster.tile_width) * cfg.raster.tile_height * cfg.tile_samples();
    const std::string& a = cfg.hiz.algorithm;
    if (a == "zmask")
        return spt / cfg.hiz.zmask_samples * zmask_entry_bytes(int(cfg.hiz.zmask_samples), int(cfg.hiz.zmask_layers));
    if (a == "packed_zmask") return spt / kPackedSamples * kPackedTileBytes;
    if (a == "tzslice")
        return TzSliceLayout{int(cfg.raster.tile_width), int(cfg.raster.tile_height), int(cfg.tile_samples())}.bytes();
    return kHizEntryBytes;
}

// PACKED ZMASK: a cache line holds 4 tiles uncompressed (112 B per 64 B
// memory line), so a cache of size S holds S / 112 of them; the CacheBlock
// gets that many 64 B lines (rounded down to whole kB and whole sets:
// 16 kB -> 144 lines = 9 kB of packed lines = 15.75 kB of 112 B lines).
CacheConfig HizUnit::cache_config(const Config& cfg) {
    CacheConfig k = cfg.cache.hiz;
    if (cfg.hiz.algorithm != "packed_zmask") return k;
    const uint64_t plain_line = uint64_t(k.line_bytes) * kPackedCacheTileBytes / kPackedTileBytes;
    uint64_t lines = uint64_t(k.size_kb) * 1024 / plain_line;
    const uint64_t per_kb = 1024 / k.line_bytes;
    uint64_t q = per_kb;
    if (k.ways) { q = per_kb; while (q % k.ways) q += per_kb; }  // lcm(lines a kB, ways)
    lines = std::max<uint64_t>(lines / q, 1) * q;
    k.size_kb = uint32_t(lines / per_kb);
    return k;
}

void HizUnit::fast_clear(uint8_t* m) const {
    const uint32_t key = depth_key(format_, clear_word(format_));
    uint8_t cleared[kLineBytes];
    std::vector<uint8_t> tz;
    uint32_t stride = 0, count = 1;
    if (zmask_) {
        ZMaskEntry e = ZMaskEntry::cleared(zn_, zl_, key);
        if (packed_) packed_encode(format_, e, cleared);
        else zmask_store(e, cleared);
        stride = zbytes_;
        count = samples_per_tile_ / uint32_t(zn_);
    } else if (tz_) {
        tz.resize(tz_layout_.bytes());
        tzslice_store(TzSliceEntry::cleared(tz_layout_, key), tz.data());
    } else {
        std::memcpy(cleared, &key, 4);
        std::memcpy(cleared + 4, &key, 4);
        stride = kHizEntryBytes;
    }
    for (uint64_t i = 0; i < map_.tile_count; ++i) {
        if (tz_) { std::memcpy(m + map_.hiz_addr(i), tz.data(), tz.size()); continue; }
        for (uint32_t k = 0; k < count; ++k) std::memcpy(m + map_.hiz_addr(i) + uint64_t(k) * stride, cleared, stride);
    }
}

CoarseEntry HizUnit::coarse_interval(const uint8_t* m, uint32_t tile) const {
    const uint8_t* p = m + map_.hiz_addr(tile);
    if (tz_) return tzslice_interval(tzslice_load(tz_layout_, p));
    if (zmask_) {
        CoarseEntry u{UINT32_MAX, 0};
        for (uint32_t k = 0; k < samples_per_tile_ / uint32_t(zn_); ++k) {
            const uint8_t* q = p + uint64_t(k) * zbytes_;
            CoarseEntry e = (packed_ ? packed_decode(format_, q) : zmask_load(q, zn_, zl_)).tile_interval();
            u.zmin_key = std::min(u.zmin_key, e.zmin_key);
            u.zmax_key = std::max(u.zmax_key, e.zmax_key);
        }
        return u;
    }
    CoarseEntry e;
    std::memcpy(&e.zmin_key, p, 4);
    std::memcpy(&e.zmax_key, p + 4, 4);
    return e;
}

std::vector<HizUnit::TileCoarseStat> HizUnit::tile_coarse_stats(const uint8_t* m) const {
    std::vector<TileCoarseStat> v(map_.tile_count);
    for (uint32_t i = 0; i < map_.tile_count; ++i) v[i] = {coarse_interval(m, i).zmax_key, culls_per_tile_[i]};
    return v;
}

CoarseDecision HizUnit::oracle_tile(const TileTxn& t) {
    if (!oracle_read_) SC_REPORT_FATAL(name(), "ORACLE needs a view of the depth buffer (set_oracle)");
    const TriangleSetup& s = *t.setup;
    const TileCoverage& c = *t.cov;
    const TileGeometry& g = *oracle_geo_;
    const int n = g.n(), spt = g.samples_per_tile();
    std::vector<uint32_t>& words = oracle_words_;  // reused: this runs for every tile
    words.resize(static_cast<size_t>(spt));
    for (int l = 0; l < spt * 4 / int(kLineBytes); ++l)
        oracle_read_(map_.tile_addr(t.tile_index) + uint64_t(l) * kLineBytes,
                     reinterpret_cast<uint8_t*>(&words[size_t(l) * kLineBytes / 4]));
    // A cleared tile holds the clear value whatever its memory says.
    bool all_fail = true, all_pass = true;
    const uint32_t clearw = clear_word(format_);
    const bool cleared = tile_cleared_ && tile_cleared_(t.tile_index);
    for (int i = 0; i < spt; ++i) {
        if (!c.mask.test(i)) continue;
        int pix = i / n, px = c.tile_x * g.tile_w + pix % g.tile_w, py = c.tile_y * g.tile_h + pix / g.tile_w;
        uint32_t w = triangle_sample_word(s, *oracle_pattern_, format_, px, py, g.member(c.group, i % n));
        uint32_t old = cleared ? clearw : words[size_t(i)];
        bool pass = depth_compare(s.state.compare, depth_key(format_, w), depth_key(format_, old));
        all_fail = all_fail && !pass;
        all_pass = all_pass && pass;
    }
    return all_fail ? CoarseDecision::Cull : all_pass ? CoarseDecision::Pass : CoarseDecision::Ambiguous;
}

void HizUnit::on_feedback(FeedbackTxn& f, sc_time& delay) {
    ++feedback_msgs_;
    if (!feedback_) return;  // FORWARD, ZMASK and none take no feedback
    if (instant_ && !delay_tiles_) {
        sc_time at = timed_ ? sc_time_stamp() + delay : SC_ZERO_TIME;
        apply_feedback(f.msg, at);
    } else if (instant_) {
        fifo_.emplace_back(tested_, f.msg);
    } else {
        pending_.emplace(sc_time_stamp() + delay, f.msg);
    }
}

// A message first waits out its latency (pending_, by arrival time), then
// enters the tile FIFO stamped with the number of tiles HiZ has seen, and is
// applied once hiz.feedback_delay_tiles more tiles have passed (Paper IV's
// delay in processed tiles, Fig. 7).
// Applying a message occupies the port (`at` moves on), so messages that
// arrive meanwhile are taken in the same drain, in arrival order.
void HizUnit::drain_feedback(sc_time& at, uint64_t seen) {
    for (;;) {
        while (!pending_.empty() && pending_.begin()->first <= at) {
            fifo_.emplace_back(seen, pending_.begin()->second);
            pending_.erase(pending_.begin());
        }
        if (fifo_.empty() || seen - fifo_.front().first < delay_tiles_) return;
        FeedbackMessage m = fifo_.front().second;
        fifo_.pop_front();
        apply_feedback(m, at);
    }
}

void HizUnit::observe_feedback(const FeedbackMessage& m, const sc_time& at) {
    auto it = sent_.find((uint64_t(m.triangle_id) << 32) | m.tile_index);
    if (it == sent_.end()) return;
    observed_delay_tiles_.push_back(tested_ - it->second.seq - 1);
    if (at > it->second.at) observed_delay_ns_sum_ += (at - it->second.at).to_seconds() * 1e9;
    sent_.erase(it);
}

void HizUnit::apply_feedback(const FeedbackMessage& m, sc_time& at) {
    observe_feedback(m, at);
    if (m.triangle_id + 1 < last_raise_[m.tile_index]) { ++feedback_stale_; return; }
    // Since that triangle, writes only lowered depths: the tile's true zmax is
    // at most the message's. zmin is left alone (it only ever moves down).
    uint64_t a = map_.hiz_addr(m.tile_index), line = a - a % kLineBytes;
    uint8_t buf[kLineBytes];
    sc_time t = line_access(tlm::TLM_READ_COMMAND, line, buf, at);
    CoarseEntry e;
    std::memcpy(&e.zmin_key, buf + (a - line), 4);
    std::memcpy(&e.zmax_key, buf + (a - line) + 4, 4);
    ++feedback_applied_;
    if (m.zmax_key < e.zmax_key) {
        ++feedback_tightened_;
        e.zmax_key = std::max(m.zmax_key, e.zmin_key);
        std::memcpy(buf + (a - line) + 4, &e.zmax_key, 4);
        line_access(tlm::TLM_WRITE_COMMAND, line, buf, t);
    }
    if (timed_ && !instant_) at = max_t(at, t);  // the port was busy with it
    if (at_) AtRecorder::active()->barrier();
}

void HizUnit::report(nlohmann::json& st) const {
    st["hiz.tiles_tested"] = tested_;
    st["hiz.tiles_culled"] = culled_;
    st["hiz.tiles_passed"] = passed_;
    st["hiz.tiles_ambiguous"] = ambiguous_;
    st["hiz.culled_16"] = culled_16_;
    st["hiz.coarse_updates"] = updates_;
    st["hiz.feedback_messages"] = feedback_msgs_;
    st["hiz.feedback_applied"] = feedback_applied_;
    st["hiz.feedback_tightened"] = feedback_tightened_;
    st["hiz.feedback_stale"] = feedback_stale_;
    st["hiz.feedback_pending_at_end"] = uint64_t(pending_.size() + fifo_.size());
    if (delay_tiles_) st["hiz.feedback_delay_tiles"] = delay_tiles_;
    if (!observed_delay_tiles_.empty()) {
        // Measured delay from a tile's HiZ test to its feedback being applied:
        // tiles HiZ processed in between, and simulated ns.
        std::vector<uint64_t> v = observed_delay_tiles_;
        std::sort(v.begin(), v.end());
        double sum = 0;
        for (uint64_t x : v) sum += double(x);
        st["hiz.feedback_observed.messages"] = uint64_t(v.size());
        st["hiz.feedback_observed.delay_tiles_mean"] = sum / double(v.size());
        st["hiz.feedback_observed.delay_tiles_p50"] = v[v.size() / 2];
        st["hiz.feedback_observed.delay_tiles_p99"] = v[std::min(v.size() - 1, v.size() * 99 / 100)];
        st["hiz.feedback_observed.delay_tiles_max"] = v.back();
        st["hiz.feedback_observed.delay_ns_mean"] = observed_delay_ns_sum_ / double(v.size());
    }
    if (zmask_ || tz_) st["hiz.direction_switches"] = direction_switches_;
    if (packed_) {
        st["hiz.packed_line_decodes"] = packed_line_decodes_;
        st["hiz.packed_writes_mask_forced"] = packed_forced_writes_;
        st["hiz.packed_blocks_forced"] = packed_forced_blocks_;
    }
    if (tz_) st["hiz.tzslice_feedback_tightened"] = tz_feedback_tightened_;
}

}  // namespace stochz
