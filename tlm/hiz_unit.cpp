#include "tlm/hiz_unit.h"

#include <cstring>

#include "rtl_models/codec.h"
#include "tlm/line_access.h"
#include "tlm/trace.h"

namespace stochz {

using namespace sc_core;

HizUnit::HizUnit(sc_module_name name, const Config& cfg, const MemoryMap& map)
    : sc_module(name), tiles_in("tiles_in"), tiles_out("tiles_out"), feedback_in("feedback_in"),
      to_cache("to_cache"), enabled_(cfg.hiz.algorithm != "none"), zmask_(cfg.hiz.algorithm == "zmask"),
      zn_(int(cfg.hiz.zmask_samples)), zl_(int(cfg.hiz.zmask_layers)),
      zbytes_(zmask_entry_bytes(int(cfg.hiz.zmask_samples), int(cfg.hiz.zmask_layers))), timed_(cfg.timed()),
      format_(cfg.depth.format),
      samples_per_tile_(cfg.raster.tile_width * cfg.raster.tile_height * cfg.tile_samples()), map_(map),
      latency_(cycles(cfg.hiz.latency_cycles, cfg.timing.clock_mhz)),
      pipe_(cfg.raster.fifo_depth, cfg.hiz.latency_cycles + 1, cycles(1, cfg.timing.clock_mhz)) {
    culls_per_tile_.assign(map.tile_count, 0);
    feedback_ = cfg.hiz.algorithm == "instant_feedback" || cfg.hiz.algorithm == "feedback";
    oracle_ = cfg.hiz.algorithm == "oracle";
    instant_ = cfg.hiz.algorithm == "instant_feedback" || !timed_;
    if (feedback_) last_raise_.assign(map.tile_count, 0);
    if (zmask_) {
        sub_cov_.resize(samples_per_tile_ / uint32_t(zn_));
        sub_entry_.resize(samples_per_tile_ / uint32_t(zn_));
    }
    if (timed_ && TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
    tiles_in.on_receive([this](TileTxn& t, sc_time& d) { on_tile(t, d); });
    feedback_in.on_receive([this](FeedbackTxn& f, sc_time& d) { on_feedback(f, d); });
}

sc_time HizUnit::line_access(tlm::tlm_command cmd, uint64_t addr, uint8_t* data, const sc_time& at) {
    return stochz::line_access(to_cache, gp_, cmd, addr, data, at, timed_, name());
}

void HizUnit::on_tile(TileTxn& t, sc_time& delay) {
    const sc_time now = sc_time_stamp();
    const sc_time arrival = now + delay;
    const sc_time accepted = timed_ ? pipe_.accept(arrival) : now;
    sc_time at = timed_ ? pipe_.issue(accepted) : now;
    const sc_time started = at;
    ++tested_;
    CoarseDecision dec = CoarseDecision::Ambiguous;
    if (feedback_ && !instant_) drain_feedback(at);
    if (oracle_) {
        dec = oracle_tile(t);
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
    if (timed_) at += latency_;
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
        tiles_out.send(t, d);
        done = now + d;
    }
    if (timed_) pipe_.retire(done);
    delay = timed_ ? accepted - now : SC_ZERO_TIME;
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
    for (int k = 0; k < K; ++k) {
        ZMaskSamples m;
        for (int i = 0; i < N; ++i)
            if (c.mask.test(k * N + i)) m.set(size_t(i));
        sub_cov_[size_t(k)] = m;
        if (m.none()) continue;
        any = true;
        uint64_t a = map_.hiz_addr(t.tile_index) + uint64_t(k) * zbytes_, line = a - a % kLineBytes;
        uint8_t buf[kLineBytes];
        ready = max_t(ready, line_access(tlm::TLM_READ_COMMAND, line, buf, at));
        sub_entry_[size_t(k)] = zmask_load(buf + (a - line), N, zl_);
        ZMaskTestResult r = zmask_coarse_test(s.state.compare, sub_entry_[size_t(k)], m, v.zmin_key, v.zmax_key);
        all_cull = all_cull && r.decision == CoarseDecision::Cull;
        all_pass = all_pass && r.decision == CoarseDecision::Pass;
    }
    at = ready;
    if (!any || all_cull) return CoarseDecision::Cull;
    for (int k = 0; k < K; ++k) {
        if (sub_cov_[size_t(k)].none()) continue;
        ZMaskEntry u = sub_entry_[size_t(k)];
        zmask_update_rules(rules, s.state.compare, s.state.depth_write, u, sub_cov_[size_t(k)], v.zmin_key,
                           v.zmax_key);
        uint8_t before[kLineBytes], after[kLineBytes];
        zmask_store(sub_entry_[size_t(k)], before);
        zmask_store(u, after);
        if (std::memcmp(before, after, zbytes_) == 0) continue;
        ++updates_;
        uint64_t a = map_.hiz_addr(t.tile_index) + uint64_t(k) * zbytes_, line = a - a % kLineBytes;
        uint8_t buf[kLineBytes];
        line_access(tlm::TLM_READ_COMMAND, line, buf, at);  // the other entries of the line
        std::memcpy(buf + (a - line), after, zbytes_);
        line_access(tlm::TLM_WRITE_COMMAND, line, buf, at);
    }
    return all_pass ? CoarseDecision::Pass : CoarseDecision::Ambiguous;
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
    if (instant_) {
        sc_time at = timed_ ? sc_time_stamp() + delay : SC_ZERO_TIME;
        apply_feedback(f.msg, at);
    } else {
        pending_.emplace(sc_time_stamp() + delay, f.msg);
    }
}

void HizUnit::drain_feedback(sc_time& at) {
    while (!pending_.empty() && pending_.begin()->first <= at) {
        FeedbackMessage m = pending_.begin()->second;
        pending_.erase(pending_.begin());
        apply_feedback(m, at);
    }
}

void HizUnit::apply_feedback(const FeedbackMessage& m, sc_time& at) {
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
    st["hiz.feedback_pending_at_end"] = uint64_t(pending_.size());
}

}  // namespace stochz
