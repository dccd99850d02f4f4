#include "tlm/depth_unit.h"

#include <algorithm>
#include <cstring>

#include "rtl_models/codec.h"
#include "rtl_models/depth_test_core.h"
#include "rtl_models/tile_table.h"
#include "tlm/line_access.h"
#include "tlm/trace.h"

namespace stochz {

using namespace sc_core;

DepthUnit::DepthUnit(sc_module_name name, const Config& cfg, const MemoryMap& map,
                     const SamplePattern& pattern, const TileGeometry& geo)
    : sc_module(name), tiles_in("tiles_in"), feedback_out("feedback_out"),
      to_depth_cache("to_depth_cache"), to_tile_table("to_tile_table"), pattern_(pattern), geo_(geo),
      map_(map), format_(cfg.depth.format), timed_(cfg.timed()), clock_mhz_(cfg.timing.clock_mhz),
      samples_per_cycle_(cfg.ztest.samples_per_cycle),
      pipe_(cfg.ztest.fifo_depth, cfg.ztest.tiles_in_flight, cycles(1, cfg.timing.clock_mhz)),
      words_(size_t(geo.samples_per_tile())) {
    tiles_in.on_receive([this](TileTxn& t, sc_time& d) { on_tile(t, d); });
    feedback_ = cfg.hiz.algorithm == "instant_feedback" || cfg.hiz.algorithm == "feedback";
    feedback_latency_ = cfg.hiz.algorithm == "feedback" ? sc_time(cfg.hiz.feedback_latency_ns, SC_NS) : SC_ZERO_TIME;
    if (timed_ && TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
}

sc_time DepthUnit::line_access(tlm_utils::simple_initiator_socket<DepthUnit>& port, tlm::tlm_command cmd,
                               uint64_t addr, uint8_t* data, const sc_time& at) {
    return stochz::line_access(port, gp_, cmd, addr, data, at, timed_, name());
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

    // Which lines the triangle covers, and which of those must be read.
    const bool skip_compare = t.decision == CoarseDecision::Pass;
    uint8_t touched[kMaxTileSamples / 16] = {};
    uint8_t need_read[kMaxTileSamples / 16] = {};
    for (uint32_t l = 0; l < lines; ++l) {
        uint32_t bits = uint32_t(cov.mask.w[l / 4] >> ((l % 4) * 16)) & 0xffffu;
        touched[l] = bits != 0;
        bool full_line = bits == 0xffffu;
        need_read[l] = touched[l] && !header.clear && !(skip_compare && s.state.depth_write && full_line);
    }
    const uint64_t base = map_.tile_addr(t.tile_index);
    sc_time data_ready = at;
    const bool header_was_clear = header.clear;
    if (header.clear) {
        ++tiles_cleared_;
        std::fill(words_.begin(), words_.end(), clear_word(format_));
    } else {
        for (uint32_t l = 0; l < lines; ++l) {
            if (!need_read[l]) continue;
            ++lines_read_;
            sc_time c = line_access(to_depth_cache, tlm::TLM_READ_COMMAND, base + l * kLineBytes,
                                    reinterpret_cast<uint8_t*>(&words_[l * kSamplesPerLine]), at);
            data_ready = max_t(data_ready, c);
        }
    }

    DepthTestResult r = depth_test_tile(s, cov, pattern_, geo_, format_, skip_compare, words_.data(),
                                        t.shaded_words);  // fragment shader: depth output
    tested_ += r.tested;
    passed_ += r.passed;
    written_ += r.written;

    sc_time compute_done = data_ready;
    if (timed_) {
        sc_time start = max_t(data_ready, compute_free_);
        compute_done = start + cycles((cov.covered + samples_per_cycle_ - 1) / samples_per_cycle_, clock_mhz_);
        compute_free_ = compute_done;
    }
    sc_time done = compute_done;
    // Write back: every line of a tile leaving the cleared state, else the
    // lines that had a sample written.
    if (header.clear || r.written) {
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
    }
    if (header.clear) {
        header.clear = false;
        header.mode = kCodecModeRaw;
        header.lines = 0;
        uint32_t w = header.pack();
        std::memcpy(hbuf + (ha - hline), &w, 4);
        ++header_writes_;
        sc_time c = line_access(to_tile_table, tlm::TLM_WRITE_COMMAND, hline, hbuf, compute_done);
        done = max_t(done, c);
    }
    if (feedback_ && r.written) {
        // The tile's exact bounds after this triangle: the lines this tile
        // access did not hold are read with debug transport (the depth unit
        // knows the whole tile, as Paper IV's tile cache does; no traffic).
        uint32_t lo = UINT32_MAX, hi = 0;
        uint8_t line_buf[kLineBytes];
        for (uint32_t l = 0; l < lines; ++l) {
            const uint32_t* w = &words_[l * kSamplesPerLine];
            bool held = header_was_clear || touched[l];
            if (!held) {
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
        FeedbackTxn fb;
        fb.msg = FeedbackMessage{t.tile_index, lo, hi, t.triangle_id};
        sc_time d = timed_ ? done + feedback_latency_ - now : SC_ZERO_TIME;
        feedback_out.send(fb, d);
        ++feedback_sent_;
    }
    if (timed_) {
        scoreboard_[t.tile_index] = done;
        pipe_.retire(done);
    }
    t.samples_passed = r.passed;  // fragment shader: early-Z shading of the passing samples
    t.ztest_done = done;
    if (timing_log_) timing_log_->push_back({t.tile_index, t.triangle_id, issue, done});
    if (trace_ >= 0) TraceRecorder::active()->complete(trace_, header.clear ? "tile (first touch)" : "tile", issue, done, t.tile_index);
    delay = timed_ ? accepted - now : SC_ZERO_TIME;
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
}

}  // namespace stochz
