#include "tlm/depth_unit.h"

#include <algorithm>
#include <cstring>

#include "rtl_models/codec.h"
#include "rtl_models/depth_test_core.h"
#include "rtl_models/tile_table.h"
#include "tlm/at_pipeline.h"
#include "tlm/codec_unit.h"
#include "tlm/line_access.h"
#include "tlm/record.h"
#include "tlm/trace.h"

namespace stochz {

using namespace sc_core;

DepthUnit::DepthUnit(sc_module_name name, const Config& cfg, const MemoryMap& map,
                     const SamplePattern& pattern, const TileGeometry& geo)
    : sc_module(name), tiles_in("tiles_in"), feedback_out("feedback_out"),
      to_depth_cache("to_depth_cache"), to_tile_table("to_tile_table"), pattern_(pattern), geo_(geo),
      map_(map), format_(cfg.depth.format), timed_(cfg.lt()), clock_mhz_(cfg.timing.clock_mhz),
      samples_per_cycle_(cfg.ztest.samples_per_cycle),
      pipe_(cfg.ztest.fifo_depth, cfg.ztest.tiles_in_flight, cycles(1, cfg.timing.clock_mhz)),
      words_(size_t(geo.samples_per_tile())) {
    tiles_in.on_receive([this](TileTxn& t, sc_time& d) { on_tile(t, d); });
    feedback_ = cfg.hiz.algorithm == "instant_feedback" || cfg.hiz.algorithm == "feedback";
    feedback_latency_ = cfg.hiz.algorithm == "feedback" ? sc_time(cfg.hiz.feedback_latency_ns, SC_NS) : SC_ZERO_TIME;
    on_eviction_ = feedback_ && cfg.hiz.feedback_trigger == "eviction";
    if (on_eviction_) unsent_.resize(map.tile_count);
    if (timed_ && TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
    opportunistic_ = cfg.codec.options().do_opportunistic;
    headers_shared_ = cfg.codec.compressing();
}

sc_time DepthUnit::line_access(tlm_utils::simple_initiator_socket<DepthUnit>& port, tlm::tlm_command cmd,
                               uint64_t addr, uint8_t* data, const sc_time& at) {
    return stochz::line_access(port, gp_, cmd, addr, data, at, timed_, name());
}

void DepthUnit::attach_codec(CodecPort* codec) {
    codec_ = codec;
    if (codec_->needs_functions()) fns_ = std::make_unique<TileFunctions>();
    before_.resize(words_.size());
    written_mask_.resize(words_.size());
    fn_of_.resize(words_.size());
}

void DepthUnit::attach_post_function_codec(CodecPort* codec) {
    post_fn_codec_ = codec;
    before_.resize(words_.size());
    written_mask_.resize(words_.size());
    fn_of_.resize(words_.size());
}

void DepthUnit::on_tile(TileTxn& t, sc_time& delay) {
    const sc_time now = sc_time_stamp();
    const sc_time accepted = timed_ ? pipe_.accept(now + delay) : now;
    sc_time ready = SC_ZERO_TIME;
    if (timed_) {
        auto it = scoreboard_.find(t.tile_index);
        if (it != scoreboard_.end()) ready = it->second;
    }
    sc_time issue = timed_ ? pipe_.issue(accepted, ready) : now;
    if (timed_ && ready > accepted && issue == ready) ++interlock_stalls_;
    ++tiles_;
    // AT: record this tile's accesses as a depth job; the HiZ job recording
    // around it forwards the tile here.
    AtRecorder* rec = at_ ? AtRecorder::active() : nullptr;
    AtJob* hiz_job = nullptr;
    if (rec) {
        AtJob* job = at_->new_job();
        job->tile = t.tile_index;
        job->triangle_id = t.triangle_id;
        hiz_job = rec->swap(job);
        if (hiz_job) {
            hiz_job->forward_at = uint32_t(hiz_job->items.size());
            hiz_job->next = job;
        }
        rec->last_depth_job = job;
    }

    const TriangleSetup& s = *t.setup;
    const TileCoverage& cov = *t.cov;
    const uint32_t n = uint32_t(geo_.samples_per_tile());
    const uint32_t lines = n * 4 / kLineBytes;
    constexpr uint32_t kSamplesPerLine = kLineBytes / 4;

    // Tile header.
    uint64_t ha = map_.header_addr(t.tile_index), hline = ha - ha % kLineBytes;
    uint8_t hbuf[kLineBytes];
    sc_time at = line_access(to_tile_table, tlm::TLM_READ_COMMAND, hline, hbuf, issue);
    ++header_reads_;
    uint32_t hword;
    std::memcpy(&hword, hbuf + (ha - hline), 4);
    TileHeader header = TileHeader::unpack(hword);
    const TileHeader old_header = header;
    if (rec) rec->barrier();  // the header says how to read the tile
    // A tile the pre-cache codec holds compressed is loaded and stored whole.
    const bool compressed = codec_ && !header.clear && header.mode != kCodecModeRaw;
    if (codec_) codec_->begin_tile(t.tile_index);

    // Which lines the triangle covers, and which of those must be read.
    const bool skip_compare = t.decision == CoarseDecision::Pass;
    uint8_t touched[kMaxTileSamples / 16] = {};
    uint8_t need_read[kMaxTileSamples / 16] = {};
    for (uint32_t l = 0; l < lines; ++l) {
        uint32_t bits = uint32_t(cov.mask.w[l / 4] >> ((l % 4) * 16)) & 0xffffu;
        touched[l] = bits != 0;
        bool full_line = bits == 0xffffu;
        need_read[l] = touched[l] && !header.clear && !compressed && !(skip_compare && s.state.depth_write && full_line);
    }
    const uint64_t base = map_.tile_addr(t.tile_index);
    sc_time data_ready = at;
    const bool header_was_clear = header.clear;
    CodecUnit::Tile ct;
    ct.words = words_.data();
    ct.fns = fns_.get();
    if (header.clear) {
        ++tiles_cleared_;
        std::fill(words_.begin(), words_.end(), clear_word(format_));
        if (fns_) {
            fns_->fns.clear();
            std::memset(fns_->index, kClearIndex, n);
        }
    } else if (compressed) {
        ++tiles_loaded_;
        data_ready = codec_->load(t.tile_index, header, ct, at);
    } else {
        for (uint32_t l = 0; l < lines; ++l) {
            if (!need_read[l]) continue;
            ++lines_read_;
            sc_time c = line_access(to_depth_cache, tlm::TLM_READ_COMMAND, base + l * kLineBytes,
                                    reinterpret_cast<uint8_t*>(&words_[l * kSamplesPerLine]), at);
            data_ready = max_t(data_ready, c);
        }
    }

    if (fns_ || post_fn_codec_) std::memcpy(before_.data(), words_.data(), size_t(n) * 4);
    if (FrameRecorder* fr = FrameRecorder::active()) fr->depth_words_before(words_.data(), n);  // --record
    DepthTestResult r = depth_test_tile(s, cov, pattern_, geo_, format_, skip_compare, words_.data(),
                                        t.shaded_words ? t.shaded_words  // fragment shader: depth output
                                                       : t.raster_words);  // or as rasterized
    tested_ += r.tested;
    passed_ += r.passed;
    written_ += r.written;

    sc_time compute_done = data_ready;
    if (timed_) {
        sc_time start = max_t(data_ready, compute_free_);
        compute_done = start + cycles((cov.covered + samples_per_cycle_ - 1) / samples_per_cycle_, clock_mhz_);
        compute_free_ = compute_done;
    } else if (rec) {
        const sc_time c = cycles((cov.covered + samples_per_cycle_ - 1) / samples_per_cycle_, clock_mhz_);
        rec->barrier(AtResource::Compute, c, c);  // the depth-test ALUs, after the data is in
    }
    sc_time done = compute_done;
    const bool overwritten = uint32_t(r.written) == n;  // every sample of the tile is new
    // Pre-cache: compressed, cleared and wholly overwritten tiles are
    // (re)compressed; a RAW tile partly written stays RAW (Paper I §3).
    const bool via_codec = codec_ && r.written && (header.clear || compressed || overwritten);
    if (via_codec) {
        if (!header.clear && !compressed) ++raw_full_overwrites_;
        if (fns_) {
            // Merge: the triangle's depth function joins the tile's functions
            // and owns every sample it wrote.
            if (!header.clear && !compressed) fns_->fns.clear();  // overwritten: nothing old survives
            for (uint32_t i = 0; i < n; ++i) written_mask_[i] = words_[i] != before_[i] || overwritten;
            // With the shader's depth output the words are not the function's.
            if (t.shaded_words) tile_fns_.clear();
            else tile_functions(s, geo_, cov.tile_x, cov.tile_y, written_mask_.data(), tile_fns_, fn_of_.data());
            if (fns_->fns.size() + tile_fns_.size() >= kClearIndex - 1) {  // cannot index more: forget them all
                fns_->fns.clear();
                for (uint32_t i = 0; i < n; ++i)
                    if (fns_->index[i] != kClearIndex) fns_->index[i] = kNoFunction;
            }
            const uint32_t base = uint32_t(fns_->fns.size());
            fns_->fns.insert(fns_->fns.end(), tile_fns_.begin(), tile_fns_.end());
            for (uint32_t i = 0; i < n; ++i)
                if (written_mask_[i]) fns_->index[i] = tile_fns_.empty() ? kNoFunction : uint8_t(base + fn_of_[i]);
        }
        RefHint hint;
        if (opportunistic_) {
            hint.prev_valid = compressed && ct.refs_valid;
            hint.prev_lo = ct.ref_lo;
            hint.prev_hi = ct.ref_hi;
            hint.tri_valid = true;
            hint.tri_lo = cov.zmin_key;
            hint.tri_hi = cov.zmax_key;
            hint.tri_covers_tile = overwritten;
        }
        ++tiles_stored_;
        done = max_t(done, codec_->store(t.tile_index, header, ct, opportunistic_ ? &hint : nullptr, compute_done, header));
    } else if (header.clear || r.written) {
        // Write back: every line of a tile leaving the cleared state, else the
        // lines that had a sample written.
        if (codec_ && r.written) ++raw_partial_updates_;
        for (uint32_t l = 0; l < lines; ++l) {
            if (!header.clear) {
                if (!((r.line_written[l >> 6] >> (l & 63)) & 1u)) continue;
            }
            ++lines_written_;
            if (!need_read[l] && !header.clear) ++lines_write_only_;
            sc_time c = line_access(to_depth_cache, tlm::TLM_WRITE_COMMAND, base + l * kLineBytes,
                                    reinterpret_cast<uint8_t*>(&words_[l * kSamplesPerLine]), compute_done);
            done = max_t(done, c);
        }
        if (header.clear) {
            header.clear = false;
            header.mode = kCodecModeRaw;
            header.lines = 0;
        }
    }
    if (post_fn_codec_ && r.written) {
        // The samples this triangle wrote: changed words, and every covered
        // sample of a line written without being read (HiZ proved they pass).
        // An unchanged written word keeps its old function, which gives the same word.
        std::memset(written_mask_.data(), 0, n);
        for (uint32_t wi = 0; wi < (n + 63) / 64; ++wi)
            for (uint64_t bits = cov.mask.w[wi]; bits; bits &= bits - 1) {
                const uint32_t i = wi * 64 + uint32_t(__builtin_ctzll(bits));
                const bool read = header_was_clear || need_read[i / kSamplesPerLine];
                written_mask_[i] = read ? words_[i] != before_[i] : s.state.depth_write;
            }
        if (t.shaded_words) {
            post_fn_codec_->merge_function(t.tile_index, nullptr, written_mask_.data());
        } else {
            // One function per descriptor block the triangle wrote (one unless
            // blocks are smaller than the tile), each owning its block's samples.
            tile_functions(s, geo_, cov.tile_x, cov.tile_y, written_mask_.data(), tile_fns_, fn_of_.data());
            if (tile_fns_.size() == 1) {
                post_fn_codec_->merge_function(t.tile_index, &tile_fns_[0], written_mask_.data());
            } else {
                block_mask_.resize(n);
                for (size_t j = 0; j < tile_fns_.size(); ++j) {
                    for (uint32_t i = 0; i < n; ++i) block_mask_[i] = written_mask_[i] && fn_of_[i] == j;
                    post_fn_codec_->merge_function(t.tile_index, &tile_fns_[j], block_mask_.data());
                }
            }
        }
    }
    if (header != old_header) {
        // With a compressing codec the codec writes headers too (post-cache
        // evictions, hybrid): the line may have changed since it was read, so
        // the write is a fresh read-modify-write of it.
        // The header goes out with the data: after the compressor when the
        // codec stored the tile, else alongside the line writes.
        sc_time hat = via_codec ? done : compute_done;
        if (headers_shared_) hat = line_access(to_tile_table, tlm::TLM_READ_COMMAND, hline, hbuf, hat);
        uint32_t w = header.pack();
        std::memcpy(hbuf + (ha - hline), &w, 4);
        ++header_writes_;
        sc_time c = line_access(to_tile_table, tlm::TLM_WRITE_COMMAND, hline, hbuf, hat);
        done = max_t(done, c);
    }
    if (codec_) codec_->end_tile();
    if (feedback_ && r.written) send_feedback(t, header_was_clear || compressed || via_codec, touched, done, now);
    if (FrameRecorder* fr = FrameRecorder::active())  // --record
        fr->depth_tile(t, r, old_header, header, issue, done, need_read, header_was_clear || compressed, via_codec, words_.data());
    if (timed_) {
        scoreboard_[t.tile_index] = done;
        pipe_.retire(done);
    }
    t.samples_passed = r.passed;  // fragment shader: early-Z shading of the passing samples
    t.ztest_done = done;
    if (timing_log_) timing_log_->push_back({t.tile_index, t.triangle_id, issue, done});
    if (trace_ >= 0) TraceRecorder::active()->complete(trace_, header_was_clear ? "tile (first touch)" : "tile", issue, done, t.tile_index);
    if (rec) rec->swap(hiz_job);
    delay = timed_ ? accepted - now : SC_ZERO_TIME;
}

void DepthUnit::tile_bounds(const TileTxn& t, bool whole, const uint8_t* held, uint32_t& lo, uint32_t& hi) {
    // The tile's exact bounds after this triangle: the lines this tile
    // access did not hold are read with debug transport (the depth unit
    // knows the whole tile, as Paper IV's tile cache does; no traffic).
    const uint32_t lines = uint32_t(geo_.samples_per_tile()) * 4 / kLineBytes;
    constexpr uint32_t kSamplesPerLine = kLineBytes / 4;
    const uint64_t base = map_.tile_addr(t.tile_index);
    lo = UINT32_MAX;
    hi = 0;
    uint8_t line_buf[kLineBytes];
    for (uint32_t l = 0; l < lines; ++l) {
        const uint32_t* w = &words_[l * kSamplesPerLine];
        if (!whole && !held[l]) {
            prepare_line(gp_, tlm::TLM_READ_COMMAND, base + l * kLineBytes, line_buf);
            to_depth_cache->transport_dbg(gp_);
            w = reinterpret_cast<const uint32_t*>(line_buf);
        }
        for (uint32_t i = 0; i < kSamplesPerLine; ++i) {
            uint32_t k = depth_key(format_, w[i]);
            lo = std::min(lo, k);
            hi = std::max(hi, k);
        }
    }
}

void DepthUnit::send_feedback(const TileTxn& t, bool whole, const uint8_t* held, const sc_time& done, const sc_time& now) {
    uint32_t lo, hi;
    tile_bounds(t, whole, held, lo, hi);
    if (on_eviction_) {
        // Held until the depth cache evicts a line of the tile. A later
        // update replaces them: the message always names the last triangle
        // that wrote the tile, so HiZ's stale rule (drop it if a raising
        // triangle passed HiZ since) stays exact.
        unsent_[t.tile_index] = {true, lo, hi, t.triangle_id, done};
        return;
    }
    FeedbackTxn fb;
    fb.msg = FeedbackMessage{t.tile_index, lo, hi, t.triangle_id};
    ++feedback_sent_;
    if (at_) {  // AT: leaves when the depth stage has finished the tile
        AtRecorder::active()->current()->feedback.push_back(fb.msg);
        return;
    }
    sc_time d = timed_ ? done + feedback_latency_ - now : SC_ZERO_TIME;
    if (FrameRecorder* fr = FrameRecorder::active()) fr->feedback_sent(fb.msg, done, now + d);  // --record
    feedback_out.send(fb, d);
}

void DepthUnit::deliver_feedback(const FeedbackMessage& m) {
    FeedbackTxn fb;
    fb.msg = m;
    sc_time d = feedback_latency_;
    feedback_out.send(fb, d);
}

void DepthUnit::on_depth_evict(uint64_t line_addr, uint32_t line_bytes, const sc_time& at) {
    ++evictions_seen_;
    const uint64_t end = map_.depth_base + map_.tile_count * map_.tile_bytes;
    if (line_addr < map_.depth_base || line_addr >= end) return;
    // A line is part of one tile, or (post-cache placement, or lines longer
    // than a tile) holds whole tiles.
    const uint64_t first = (line_addr - map_.depth_base) / map_.tile_bytes;
    const uint64_t last = std::min(map_.tile_count, (line_addr + line_bytes - map_.depth_base + map_.tile_bytes - 1) / map_.tile_bytes);
    const sc_time now = sc_time_stamp();
    for (uint64_t tile = first; tile < last; ++tile) {
        UnsentBounds& u = unsent_[tile];
        if (!u.valid) continue;  // not written since its last message (or never this frame)
        u.valid = false;
        FeedbackTxn fb;
        fb.msg = FeedbackMessage{uint32_t(tile), u.lo, u.hi, u.triangle_id};
        if (at_ && AtRecorder::active()->current()) {
            // AT: sent when the tile access whose miss evicted the line is done.
            AtRecorder::active()->current()->feedback.push_back(fb.msg);
            ++feedback_sent_;
            continue;
        }
        // A line may leave while the tile's last update is still in flight
        // (tiles overlap): the bounds exist once that update is done.
        sc_time d = timed_ ? max_t(at, u.done) + feedback_latency_ - now : SC_ZERO_TIME;
        if (FrameRecorder* fr = FrameRecorder::active()) fr->feedback_sent(fb.msg, max_t(at, u.done), now + d);  // --record
        feedback_out.send(fb, d);
        ++feedback_sent_;
    }
}

void DepthUnit::report(nlohmann::json& st) const {
    st["ztest.tiles"] = tiles_;
    st["ztest.samples_tested"] = tested_;
    st["ztest.samples_passed"] = passed_;
    st["ztest.samples_written"] = written_;
    st["ztest.lines_read"] = lines_read_;
    st["ztest.lines_written"] = lines_written_;
    st["ztest.lines_written_without_read"] = lines_write_only_;
    st["ztest.tiles_first_touch_after_clear"] = tiles_cleared_;
    st["ztest.header_reads"] = header_reads_;
    st["ztest.header_writes"] = header_writes_;
    st["ztest.interlock_stalls"] = interlock_stalls_;
    st["ztest.feedback_sent"] = feedback_sent_;
    if (on_eviction_) {
        uint64_t unsent = 0;
        for (const UnsentBounds& u : unsent_) unsent += u.valid;
        st["ztest.feedback_depth_cache_evictions"] = evictions_seen_;
        st["ztest.feedback_unsent_at_end"] = unsent;  // tiles still in the cache at the frame's end
    }
    if (codec_) {
        st["ztest.tiles_loaded_compressed"] = tiles_loaded_;
        st["ztest.tiles_stored_via_codec"] = tiles_stored_;
        st["ztest.raw_tiles_updated_per_line"] = raw_partial_updates_;
        st["ztest.raw_tiles_overwritten"] = raw_full_overwrites_;
    }
}

}  // namespace stochz
