#include "tlm/codec_unit.h"

#include <cstring>
#include <stdexcept>

#include "rtl_models/tile_sites.h"
#include "tlm/cache_block.h"
#include "tlm/line_access.h"
#include "tlm/at_job.h"
#include "tlm/record.h"
#include "tlm/trace.h"

namespace stochz {

using namespace sc_core;

void tile_functions(const TriangleSetup& s, const TileGeometry& geo, int tile_x, int tile_y, const uint8_t* want,
                    std::vector<StoredFunction>& out, uint8_t* fn_of) {
    out.clear();
    const uint32_t n = uint32_t(geo.samples_per_tile());
    if (!s.stochastic) {
        StoredFunction f;
        f.kind = DepthFunctionKind::StaticPlane;
        f.plane = s.plane;
        out.push_back(f);
        for (uint32_t i = 0; i < n; ++i) fn_of[i] = 0;
        return;
    }
    // Samples are pixel row-major, then slot; a block is 8x8 pixels of the fixed grid.
    const int x0 = tile_x * geo.tile_w, y0 = tile_y * geo.tile_h, spp = geo.n();
    const int bw = (geo.tile_w + kDescriptorBlock - 1) / kDescriptorBlock;
    const int blocks = bw * ((geo.tile_h + kDescriptorBlock - 1) / kDescriptorBlock);
    uint8_t slot[(64 / kDescriptorBlock) * (64 / kDescriptorBlock)];
    std::memset(slot, 0xff, sizeof slot);
    for (uint32_t i = 0; i < n; ++i) {
        if (!want[i]) continue;
        const int p = int(i) / spp, lx = p % geo.tile_w, ly = p / geo.tile_w;
        const int b = blocks > 1 ? (ly / kDescriptorBlock) * bw + lx / kDescriptorBlock : 0;
        if (slot[b] == 0xff) {
            StoredFunction f;
            f.kind = s.fn.kind;
            f.fn = s.block_function(x0 + lx, y0 + ly);  // the function of the sample's block
            slot[b] = uint8_t(out.size());
            out.push_back(f);
        }
        fn_of[i] = slot[b];
    }
}

static CodecUnit::Placement parse_placement(const Config::Codec& c) {
    if (!c.compressing()) return CodecUnit::Placement::None;
    if (c.placement == "pre") return CodecUnit::Placement::Pre;
    if (c.placement == "hybrid") return CodecUnit::Placement::Hybrid;
    return CodecUnit::Placement::Post;
}

CodecUnit::CodecUnit(sc_module_name name, const Config& cfg, const MemoryMap& map, const SamplePattern& pattern,
                     const TileGeometry& geo, const DepthGlobals* globals, std::unique_ptr<TileCodec> codec)
    : sc_module(name), from_cache("from_cache"), to_memory("to_memory"), to_tile_table("to_tile_table"),
      cfg_(cfg.codec), placement_(parse_placement(cfg.codec)),
      codec_(codec ? std::move(codec) : make_codec(cfg.codec.options())), map_(map),
      pattern_(pattern), geo_(geo), globals_(globals), format_(cfg.depth.format), timed_(cfg.lt()),
      c_lat_(cycles(cfg.codec.compress_cycles, cfg.timing.clock_mhz)),
      c_int_(cycles(cfg.codec.compress_interval_cycles, cfg.timing.clock_mhz)),
      d_lat_(cycles(cfg.codec.decompress_cycles, cfg.timing.clock_mhz)),
      d_int_(cycles(cfg.codec.decompress_interval_cycles, cfg.timing.clock_mhz)),
      transaction_bytes_(cfg.memory.transaction_bytes) {
    if (!codec_) throw std::logic_error("make_codec has no codec named " + cfg.codec.name);  // config accepts only its names
    if (placement_ == Placement::Hybrid) {
        CodecOptions o = cfg.codec.options();
        o.do_opportunistic = false;
        brute_owned_ = make_codec(o);
        brute_ = brute_owned_ ? brute_owned_.get() : codec_.get();  // a testbench's codec does both
    }
    from_cache.register_b_transport(this, &CodecUnit::b_transport);
    from_cache.register_transport_dbg(this, &CodecUnit::transport_dbg);
    const uint32_t n = uint32_t(geo_.samples_per_tile());
    ctx_.format = format_;
    ctx_.clear_word = clear_word(format_);
    ctx_.n = n;
    ctx_.tile_w = uint32_t(geo_.tile_w);
    ctx_.tile_h = uint32_t(geo_.tile_h);
    ctx_.tile_n = uint32_t(geo_.n());
    ctx_.globals = globals_;
    // Depth offset sees only words; the others may evaluate or predict at the sample sites.
    want_sites_ = cfg.codec.compressing() && cfg.codec.name != "depth_offset";
    if (want_sites_) sites_.resize(n);
    lines_.resize(size_t(n) * 4 + kLineBytes);
    hybrid_lines_.resize(size_t(n) * 4 + kLineBytes);
    post_words_.resize(n);
    if (codec_->needs_functions()) post_fns_ = std::make_unique<TileFunctions>();
    if (timed_ && cfg.codec.compressing() && TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
}

const char* CodecUnit::placement() const {
    switch (placement_) {
        case Placement::Pre: return "pre";
        case Placement::Post: return "post";
        case Placement::Hybrid: return "hybrid";
        default: return "none";
    }
}

void CodecUnit::attach_depth_cache(CacheBlock* cache) {
    depth_cache_ = cache;
    if (placement_ == Placement::Hybrid)
        cache->set_evict_hook([this](uint64_t addr, const uint8_t*, const sc_time& at, sc_time& done) {
            return on_depth_evict(addr, at, done);
        });
}

const TileContext& CodecUnit::context(uint32_t tile) {
    if (want_sites_ && ctx_tile_ != int64_t(tile)) {
        const int st = geo_.screen_tiles(), g = int(tile) / st, r = int(tile) % st;
        tile_sample_sites(pattern_, geo_, r % geo_.tiles_x(), r / geo_.tiles_x(), g, sites_.data());
        ctx_.sites = sites_.data();
        ctx_tile_ = int64_t(tile);
    }
    return ctx_;
}

sc_time CodecUnit::book(SlotCalendar& port, const sc_time& at, const sc_time& interval, const sc_time& latency,
                        const char* what, uint32_t tile) {
    if (AtRecorder* rec = AtRecorder::active()) {
        // AT: the compressor / decompressor as a unit of the tile's job; on a
        // post-cache fill, time on the fill's path (an eviction's compression
        // is posted with its write-back).
        if (rec->in_cache_access()) {
            if (&port == &decompress_port_) rec->fill_extra(latency);
        } else rec->barrier(&port == &compress_port_ ? AtResource::Compressor : AtResource::Decompressor, latency, interval);
    }
    if (!timed_) return sc_time_stamp();
    const sc_time start = port.book(at, interval, sc_time_stamp());
    if (trace_ >= 0) TraceRecorder::active()->complete(trace_, what, start, start + latency, tile);
    return start + latency;
}

sc_time CodecUnit::line_io(tlm::tlm_command cmd, uint64_t addr, uint8_t* data, const sc_time& at) {
    if (placement_ != Placement::Post || transaction_bytes_ == kLineBytes)
        return line_access(to_memory, gp_, cmd, addr, data, at, timed_, name());
    // Post-cache: straight onto the bus, in its transaction size.
    const sc_time now = sc_time_stamp();
    sc_time done = at;
    for (uint32_t off = 0; off < kLineBytes; off += transaction_bytes_) {
        prepare_line(gp_, cmd, addr + off, data + off, transaction_bytes_);
        sc_time d = timed_ ? at - now : SC_ZERO_TIME;
        to_memory->b_transport(gp_, d);
        if (gp_.is_response_error()) SC_REPORT_FATAL(name(), ("line access failed: " + gp_.get_response_string()).c_str());
        done = max_t(done, now + d);
    }
    return timed_ ? done : now;
}

sc_time CodecUnit::header_read(uint32_t tile, const sc_time& at, TileHeader& h) {
    uint8_t line[kLineBytes];
    const uint64_t a = map_.header_addr(tile), l = a - a % kLineBytes;
    sc_time done = line_access(to_tile_table, hgp_, tlm::TLM_READ_COMMAND, l, line, at, timed_, name());
    uint32_t w;
    std::memcpy(&w, line + (a - l), 4);
    h = TileHeader::unpack(w);
    ++header_reads_;
    return done;
}

sc_time CodecUnit::header_write(uint32_t tile, const TileHeader& h, const sc_time& at) {
    // Read-modify-write of the header's line in the tile-table cache.
    uint8_t line[kLineBytes];
    const uint64_t a = map_.header_addr(tile), l = a - a % kLineBytes;
    sc_time t = line_access(to_tile_table, hgp_, tlm::TLM_READ_COMMAND, l, line, at, timed_, name());
    const uint32_t w = h.pack();
    std::memcpy(line + (a - l), &w, 4);
    ++header_writes_;
    return line_access(to_tile_table, hgp_, tlm::TLM_WRITE_COMMAND, l, line, t, timed_, name());
}

TileHeader CodecUnit::header_peek(uint32_t tile) {
    uint8_t line[kLineBytes];
    const uint64_t a = map_.header_addr(tile), l = a - a % kLineBytes;
    prepare_line(hgp_, tlm::TLM_READ_COMMAND, l, line);
    to_tile_table->transport_dbg(hgp_);
    uint32_t w;
    std::memcpy(&w, line + (a - l), 4);
    return TileHeader::unpack(w);
}

sc_time CodecUnit::load(uint32_t tile, const TileHeader& h, Tile& t, const sc_time& at) {
    const uint64_t base = map_.tile_addr(tile);
    sc_time ready = at;
    for (uint32_t l = 0; l < h.lines; ++l) ready = max_t(ready, line_io(tlm::TLM_READ_COMMAND, base + l * kLineBytes, &lines_[l * kLineBytes], at));
    lines_in_ += h.lines;
    // After the reads: a fill may have evicted another tile through the hybrid hook.
    const TileContext& ctx = context(tile);
    TileSamples s;
    s.words = t.words;
    s.fns = t.fns;
    if (t.fns) {
        t.fns->fns.clear();
        std::memset(t.fns->index, kNoFunction, ctx.n);
    }
    ++decompress_calls_;
    if (!codec_->decompress(ctx, lines_.data(), h.lines, h.mode, s))
        SC_REPORT_FATAL(name(), ("tile " + std::to_string(tile) + " does not decode (mode " + std::to_string(h.mode) + ")").c_str());
    t.refs_valid = s.refs_valid;
    t.ref_lo = s.ref_lo;
    t.ref_hi = s.ref_hi;
    const sc_time done = book(decompress_port_, ready, d_int_, d_lat_, "decompress", tile);
    if (FrameRecorder* fr = FrameRecorder::active()) fr->codec(rec::CodecKind::Decompress, tile, ready, done, h, h, true);  // --record
    return done;
}

sc_time CodecUnit::store(uint32_t tile, const TileHeader& old, Tile& t, const RefHint* hint, const sc_time& at,
                         TileHeader& now) {
    const TileContext& ctx = context(tile);
    TileSamples s;
    s.words = t.words;
    s.fns = t.fns;
    s.hint = hint;
    ++compress_calls_;
    if (!old.clear && old.mode != kCodecModeRaw) ++recompressions_;
    CompressResult r = codec_->compress(ctx, s, lines_.data());
    const sc_time ready = book(compress_port_, at, c_int_, c_lat_, "compress", tile);
    const uint32_t raw_lines = ctx.raw_lines();
    if (r.ok) {
        ++compress_ok_;
    } else {
        ++compress_failures_;
        raw_store(t.words, ctx.n, lines_.data());
        r.mode = kCodecModeRaw;
        r.lines = raw_lines;
    }
    const uint64_t base = map_.tile_addr(tile);
    sc_time done = ready;
    for (uint32_t l = 0; l < r.lines; ++l)
        done = max_t(done, line_io(tlm::TLM_WRITE_COMMAND, base + l * kLineBytes, &lines_[l * kLineBytes], ready));
    lines_out_ += r.lines;
    // Pre-cache: lines the tile held before and no longer uses are dead.
    if (pre_cache() && depth_cache_) {
        const uint32_t had = old.clear ? 0 : old.mode == kCodecModeRaw ? raw_lines : old.lines;
        for (uint32_t l = r.lines; l < had; ++l) {
            depth_cache_->drop(base + l * kLineBytes, done);
            ++stale_lines_dropped_;
        }
    }
    now.clear = false;
    now.mode = r.ok ? r.mode : uint8_t(kCodecModeRaw);
    now.lines = r.ok ? uint8_t(r.lines) : uint8_t(0);
    if (FrameRecorder* fr = FrameRecorder::active()) fr->codec(rec::CodecKind::Compress, tile, at, done, old, now, r.ok);  // --record
    return done;
}

// Post-cache: the depth cache's whole-tile fills and write-backs.
void CodecUnit::b_transport(tlm::tlm_generic_payload& gp, sc_time& delay) {
    if (placement_ != Placement::Post) {  // RAW: lines pass through unchanged
        ++lines_forwarded_;
        to_memory->b_transport(gp, delay);
        return;
    }
    const uint64_t addr = gp.get_address();
    if (gp.get_data_length() != map_.tile_bytes || (addr - map_.depth_base) % map_.tile_bytes ||
        map_.stream_of(addr) != Stream::Depth) {
        gp.set_response_status(tlm::TLM_BURST_ERROR_RESPONSE);
        return;
    }
    const uint32_t tile = uint32_t((addr - map_.depth_base) / map_.tile_bytes);
    const sc_time now = sc_time_stamp();
    const sc_time at = now + delay;
    TileHeader h;
    sc_time t = header_read(tile, at, h);
    Tile tl;
    tl.words = post_words_.data();
    tl.fns = post_functions() ? &resident(tile) : nullptr;
    const uint32_t n = uint32_t(geo_.samples_per_tile()), raw_lines = n * 4 / kLineBytes;
    if (gp.is_read()) {
        if (h.clear) {
            ++clear_fills_;  // a cleared tile is created, not read
            std::fill(post_words_.begin(), post_words_.end(), clear_word(format_));
        } else if (h.mode == kCodecModeRaw) {
            sc_time r = t;
            uint8_t* d = reinterpret_cast<uint8_t*>(post_words_.data());
            for (uint32_t l = 0; l < raw_lines; ++l) r = max_t(r, line_io(tlm::TLM_READ_COMMAND, addr + l * kLineBytes, d + l * kLineBytes, t));
            lines_in_ += raw_lines;
            t = r;
        } else {
            t = load(tile, h, tl, t);
        }
        if (tl.fns && (h.clear || h.mode == kCodecModeRaw)) {
            // No functions known: cleared samples are cleared, RAW ones from no function.
            tl.fns->fns.clear();
            for (uint32_t i = 0; i < n; ++i)
                tl.fns->index[i] = post_words_[i] == clear_word(format_) ? kClearIndex : kNoFunction;
        }
        raw_store(post_words_.data(), n, gp.get_data_ptr());
    } else {
        raw_load(gp.get_data_ptr(), raw_lines, post_words_.data(), n);
        TileHeader nh;
        t = store(tile, h, tl, nullptr, t, nh);
        if (nh != h) t = max_t(t, header_write(tile, nh, t));
    }
    gp.set_response_status(tlm::TLM_OK_RESPONSE);
    delay = timed_ ? t - now : SC_ZERO_TIME;
}

TileFunctions& CodecUnit::resident(uint32_t tile) {
    auto& p = resident_[tile];
    if (!p) {
        p = std::make_unique<TileFunctions>();
        std::memset(p->index, kNoFunction, sizeof(p->index));
    }
    return *p;
}

void CodecUnit::merge_function(uint32_t tile, const StoredFunction* f, const uint8_t* written) {
    TileFunctions& t = resident(tile);
    const uint32_t n = uint32_t(geo_.samples_per_tile());
    if (t.fns.size() >= 32) {
        // Keep the list short between write-backs: drop functions no sample uses.
        uint8_t remap[256];
        std::memset(remap, kNoFunction, sizeof(remap));
        for (uint32_t i = 0; i < n; ++i)
            if (t.index[i] < t.fns.size()) remap[t.index[i]] = 0;
        std::vector<StoredFunction> kept;
        for (size_t k = 0; k < t.fns.size(); ++k)
            if (remap[k] == 0) {
                remap[k] = uint8_t(kept.size());
                kept.push_back(t.fns[k]);
            }
        for (uint32_t i = 0; i < n; ++i)
            if (t.index[i] < t.fns.size()) t.index[i] = remap[t.index[i]];
        t.fns.swap(kept);
    }
    if (t.fns.size() >= kClearIndex - 1) {  // cannot index more (not reached with the compaction above)
        t.fns.clear();
        for (uint32_t i = 0; i < n; ++i)
            if (t.index[i] != kClearIndex) t.index[i] = kNoFunction;
    }
    uint8_t k = kNoFunction;
    if (f) {
        t.fns.push_back(*f);
        k = uint8_t(t.fns.size() - 1);
    }
    for (uint32_t i = 0; i < n; ++i)
        if (written[i]) t.index[i] = k;
}

bool CodecUnit::decode(uint32_t tile, const TileHeader& h, const uint8_t* lines, uint32_t* words) {
    const uint32_t n = uint32_t(geo_.samples_per_tile());
    if (h.clear) {
        std::fill(words, words + n, clear_word(format_));
        return true;
    }
    if (h.mode == kCodecModeRaw) return raw_load(lines, h.lines, words, n);
    if (h.lines == 0 || h.lines >= n * 4 / kLineBytes) return false;
    std::unique_ptr<TileFunctions> fns;
    if (codec_->needs_functions()) fns = std::make_unique<TileFunctions>();
    TileSamples s;
    s.words = words;
    s.fns = fns.get();
    return codec_->decompress(context(tile), lines, h.lines, h.mode, s);
}

void CodecUnit::debug_tile(uint32_t tile, uint32_t* words) {
    // Through the cache (pre) or through the bus to memory (post).
    const TileHeader h = header_peek(tile);
    const uint32_t n = uint32_t(geo_.samples_per_tile());
    const uint32_t lines = h.clear ? 0 : h.mode == kCodecModeRaw ? n * 4 / kLineBytes : h.lines;
    std::vector<uint8_t> buf(size_t(n) * 4 + kLineBytes);
    const uint64_t base = map_.tile_addr(tile);
    for (uint32_t l = 0; l < lines; ++l) {
        prepare_line(gp_, tlm::TLM_READ_COMMAND, base + l * kLineBytes, &buf[l * kLineBytes]);
        to_memory->transport_dbg(gp_);
    }
    if (!decode(tile, h, buf.data(), words)) SC_REPORT_FATAL(name(), "debug read of a malformed tile");
}

unsigned int CodecUnit::transport_dbg(tlm::tlm_generic_payload& gp) {
    if (placement_ != Placement::Post) return to_memory->transport_dbg(gp);
    // A debug read of one sector of a tile: decode the tile from memory.
    const uint64_t a = gp.get_address();
    if (!gp.is_read() || map_.stream_of(a) != Stream::Depth) return 0;
    const uint32_t tile = uint32_t((a - map_.depth_base) / map_.tile_bytes);
    std::vector<uint32_t> words(size_t(geo_.samples_per_tile()));
    debug_tile(tile, words.data());
    const uint64_t off = a - map_.tile_addr(tile);
    const uint32_t len = gp.get_data_length();
    if (off + len > map_.tile_bytes) return 0;
    std::memcpy(gp.get_data_ptr(), reinterpret_cast<const uint8_t*>(words.data()) + off, len);
    return len;
}

// Hybrid: a dirty line leaves the depth cache. If its tile is RAW and wholly
// present, brute-force depth offset gets a second chance at it (Paper I §3.2.2).
bool CodecUnit::on_depth_evict(uint64_t addr, const sc_time& at, sc_time& done) {
    if (map_.stream_of(addr) != Stream::Depth) return false;
    const uint32_t tile = uint32_t((addr - map_.depth_base) / map_.tile_bytes);
    if (int64_t(tile) == busy_tile_) return false;  // the depth unit is rewriting it right now
    // The line's mode: a tag bit in hardware; modelled as a debug read of the header.
    const TileHeader h = header_peek(tile);
    if (h.clear || h.mode != kCodecModeRaw) return false;
    ++evict_peeks_;
    const uint32_t n = uint32_t(geo_.samples_per_tile()), raw_lines = n * 4 / kLineBytes;
    const uint64_t base = map_.tile_addr(tile);
    std::vector<uint32_t> words(n);
    for (uint32_t l = 0; l < raw_lines; ++l)
        if (!depth_cache_->peek(base + l * kLineBytes, reinterpret_cast<uint8_t*>(&words[l * 16]))) {
            ++evict_incomplete_;
            return false;
        }
    TileSamples s;
    s.words = words.data();
    ++compress_calls_;
    CompressResult r = brute_->compress(context(tile), s, hybrid_lines_.data());
    const sc_time ready = book(compress_port_, at, c_int_, c_lat_, "compress (eviction)", tile);
    if (!r.ok) {
        ++compress_failures_;
        ++evict_failed_;
        if (FrameRecorder* fr = FrameRecorder::active()) fr->codec(rec::CodecKind::CompressOnEviction, tile, at, ready, h, h, false);  // --record
        return false;
    }
    ++compress_ok_;
    ++evict_compressed_;
    done = ready;
    for (uint32_t l = 0; l < r.lines; ++l)
        done = max_t(done, depth_cache_->write_to_memory(base + l * kLineBytes, &hybrid_lines_[l * kLineBytes], ready));
    lines_out_ += r.lines;
    for (uint32_t l = 0; l < raw_lines; ++l) depth_cache_->drop(base + l * kLineBytes, done);
    TileHeader nh;
    nh.clear = false;
    nh.mode = r.mode;
    nh.lines = uint8_t(r.lines);
    done = max_t(done, header_write(tile, nh, ready));
    if (FrameRecorder* fr = FrameRecorder::active()) fr->codec(rec::CodecKind::CompressOnEviction, tile, at, done, h, nh, true);  // --record
    return true;
}

void CodecUnit::survey(const uint8_t* mem) {
    const uint64_t tiles = map_.tile_count;
    tile_mode_.assign(tiles, 0);
    tile_stored_.assign(tiles, 0);
    std::map<std::string, uint64_t> per_mode;
    uint64_t stored = 0, written_tiles = 0, compressed_bytes = 0;
    for (uint64_t i = 0; i < tiles; ++i) {
        uint32_t w;
        std::memcpy(&w, mem + map_.header_addr(i), 4);
        const TileHeader h = TileHeader::unpack(w);
        if (h.clear) {
            tile_mode_[i] = 0xff;
            ++per_mode["clear"];
            continue;
        }
        ++written_tiles;
        tile_mode_[i] = h.mode;
        const uint32_t b = h.mode == kCodecModeRaw ? uint32_t(map_.tile_bytes) : uint32_t(h.lines) * kLineBytes;
        tile_stored_[i] = b;
        stored += b;
        if (h.mode != kCodecModeRaw) compressed_bytes += b;
        ++per_mode[codec_->mode_name(h.mode)];
    }
    survey_ = nlohmann::json::object();
    for (auto& kv : per_mode) survey_["codec.tiles." + kv.first] = kv.second;
    survey_["codec.stored_bytes"] = stored;
    survey_["codec.compressed_bytes"] = compressed_bytes;
    survey_["codec.stored_fraction_of_raw"] = written_tiles ? double(stored) / double(written_tiles * map_.tile_bytes) : 1.0;
}

void CodecUnit::report(nlohmann::json& st) const {
    st["codec.name"] = cfg_.name;
    st["codec.placement"] = placement();
    st["codec.compress_calls"] = compress_calls_;
    st["codec.decompress_calls"] = decompress_calls_;
    st["codec.lines_forwarded"] = lines_forwarded_;
    st["codec.compress_ok"] = compress_ok_;
    st["codec.compress_failures"] = compress_failures_;
    st["codec.recompressions"] = recompressions_;
    st["codec.lines_read"] = lines_in_;
    st["codec.lines_written"] = lines_out_;
    st["codec.header_reads"] = header_reads_;
    st["codec.header_writes"] = header_writes_;
    st["codec.stale_lines_dropped"] = stale_lines_dropped_;
    st["codec.post_clear_fills"] = clear_fills_;
    st["codec.compress_port.busy_ns"] = sc_time::from_value(compress_port_.busy_value()).to_seconds() * 1e9;
    st["codec.compress_port.wait_ns"] = sc_time::from_value(compress_port_.waited_value()).to_seconds() * 1e9;
    st["codec.decompress_port.busy_ns"] = sc_time::from_value(decompress_port_.busy_value()).to_seconds() * 1e9;
    st["codec.decompress_port.wait_ns"] = sc_time::from_value(decompress_port_.waited_value()).to_seconds() * 1e9;
    if (placement_ == Placement::Hybrid) {
        st["codec.hybrid.evictions_peeked"] = evict_peeks_;
        st["codec.hybrid.tile_not_present"] = evict_incomplete_;
        st["codec.hybrid.compressed_on_eviction"] = evict_compressed_;
        st["codec.hybrid.failed_on_eviction"] = evict_failed_;
    }
    for (auto it = survey_.begin(); it != survey_.end(); ++it) st[it.key()] = it.value();
}

}  // namespace stochz
