#include "tlm/fragment_shader.h"

#include "tlm/at_job.h"
#include "tlm/trace.h"

namespace stochz {

using namespace sc_core;

FragmentShader::FragmentShader(sc_module_name name, const Config& cfg, const SamplePattern& pattern,
                               const TileGeometry& geo, const std::vector<ShaderState>* shaders)
    : sc_module(name), tiles_in("tiles_in"), tiles_out("tiles_out"), pattern_(pattern), geo_(geo),
      format_(cfg.depth.format), shaders_(shaders), timed_(cfg.lt()), at_mode_(cfg.at()), clock_mhz_(cfg.timing.clock_mhz),
      lanes_(cfg.shader.samples_per_cycle),
      pipe_(cfg.shader.fifo_depth, cfg.shader.fifo_depth, cycles(1, cfg.timing.clock_mhz)),
      words_(size_t(geo.samples_per_tile())) {
    tiles_in.on_receive([this](TileTxn& t, sc_time& d) { on_tile(t, d); });
    if (timed_ && TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
}

// Books the lanes for `samples` shaded samples at or after `at`; returns when they are done.
sc_time FragmentShader::book_shading(uint64_t samples, uint32_t cycles_per_sample, const sc_time& at, bool early) {
    const uint64_t c = shading_cycles(samples, cycles_per_sample, lanes_);
    lane_cycles_ += c;
    if (at_mode_ && c) {
        // AT: late Z holds the tile in the HiZ stage's job; early Z shades after the depth job is done.
        AtRecorder* rec = AtRecorder::active();
        const sc_time len = cycles(double(c), clock_mhz_);
        if (early) {
            if (rec->last_depth_job) rec->last_depth_job->early_shade += len;
        } else {
            rec->barrier(AtResource::Lanes, len, len);
        }
    }
    if (!timed_ || c == 0) return at;
    const sc_time len = cycles(double(c), clock_mhz_);
    const sc_time done = lanes_busy_.book(at, len, sc_time_stamp()) + len;
    last_shaded_ = max_t(last_shaded_, done);
    return done;
}

void FragmentShader::on_tile(TileTxn& t, sc_time& delay) {
    static const ShaderState kPlain;
    const ShaderState& sh = shaders_ ? (*shaders_)[t.setup->draw] : kPlain;
    const sc_time now = sc_time_stamp();
    if (sh.early_z()) {
        // Bypass to the depth unit; shade what passed once it is done.
        ++tiles_early_;
        t.samples_passed = -1;
        tiles_out.send(t, delay);
        if (t.samples_passed > 0) {
            shaded_ += uint64_t(t.samples_passed);
            shaded_early_ += uint64_t(t.samples_passed);
            book_shading(uint64_t(t.samples_passed), sh.shading_cycles, timed_ ? t.ztest_done : now, true);
        }
        return;
    }
    ++tiles_late_;
    const sc_time accepted = timed_ ? pipe_.accept(now + delay) : now;
    const sc_time issue = timed_ ? pipe_.issue(accepted) : now;
    const ShadeResult r = shade_tile(sh, *t.setup, *t.cov, pattern_, geo_, format_, cov_, words_.data());
    shaded_ += uint64_t(r.shaded);
    shaded_late_ += uint64_t(r.shaded);
    discarded_ += uint64_t(r.discarded);
    const sc_time done = book_shading(uint64_t(r.shaded), sh.shading_cycles, issue, false);
    if (trace_ >= 0) TraceRecorder::active()->complete(trace_, "shade (late Z)", issue, done, t.tile_index);
    sc_time out = done;
    if (cov_.covered == 0) {
        ++tiles_killed_;  // every sample discarded: nothing reaches the depth unit
    } else {
        TileTxn fwd = t;
        fwd.cov = &cov_;
        fwd.shaded_words = sh.depth_output ? words_.data() : nullptr;
        sc_time d = timed_ ? done - now : SC_ZERO_TIME;
        tiles_out.send(fwd, d);
        out = now + d;
        t.samples_passed = fwd.samples_passed;
        t.ztest_done = fwd.ztest_done;
    }
    if (timed_) pipe_.retire(out);
    delay = timed_ ? accepted - now : SC_ZERO_TIME;
}

void FragmentShader::report(nlohmann::json& st) const {
    st["shader.samples_shaded"] = shaded_;
    st["shader.samples_shaded_early_z"] = shaded_early_;
    st["shader.samples_shaded_late_z"] = shaded_late_;
    st["shader.samples_discarded"] = discarded_;
    st["shader.tiles_late_z"] = tiles_late_;
    st["shader.tiles_early_z"] = tiles_early_;
    st["shader.tiles_all_discarded"] = tiles_killed_;
    st["shader.lane_cycles"] = lane_cycles_;
    st["shader.busy_ns"] = sc_time::from_value(lanes_busy_.busy_value()).to_seconds() * 1e9;
}

}  // namespace stochz
