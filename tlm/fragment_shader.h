// Fragment shader block, between the HiZ unit and the depth unit: the
// depth-test order of thesis §3.2.4 / Fig. 13 (rtl_models/shader_core.h).
//   late-Z draws (depth output, side effects or may-discard): every covered
//     sample of a tile HiZ let through is shaded first; discarded samples leave
//     the coverage, depth output replaces the depth words; then the tile goes
//     on to the depth unit (dropped if nothing survives). Time: the tile
//     occupies the shader lanes for ceil(samples * shading_cycles / lanes)
//     cycles from its issue, and reaches the depth unit when that is done.
//   early-Z draws: the tile goes straight to the depth unit (the shader is
//     behind the depth test in hardware; here it is a bypass), and the samples
//     that passed the test (TileTxn::samples_passed, set by the depth unit)
//     are shaded from the moment the depth unit is done with the tile.
// Both kinds share one lane calendar (SlotCalendar), so early-Z shading and
// late-Z shading compete for the same shader.
#pragma once
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>

#include "rtl_models/shader_core.h"
#include "tlm/config.h"
#include "tlm/payloads.h"
#include "tlm/pipe_socket.h"
#include "tlm/timing.h"

namespace stochz {

class FragmentShader : public sc_core::sc_module {
public:
    PipeTargetSocket<TileTxn> tiles_in;
    PipeInitiatorSocket<TileTxn> tiles_out;

    // shaders: per-draw state indexed by TriangleSetup::draw (null: every draw early Z).
    FragmentShader(sc_core::sc_module_name name, const Config& cfg, const SamplePattern& pattern,
                   const TileGeometry& geo, const std::vector<ShaderState>* shaders);

    void report(nlohmann::json& stats) const;
    sc_time last_retire() const { return max_t(pipe_.last_retire(), last_shaded_); }

private:
    void on_tile(TileTxn& t, sc_time& delay);
    sc_time book_shading(uint64_t samples, uint32_t cycles_per_sample, const sc_time& at, bool early);

    const SamplePattern& pattern_;
    TileGeometry geo_;
    DepthFormat format_;
    const std::vector<ShaderState>* shaders_;
    bool timed_;
    bool at_mode_ = false;
    double clock_mhz_;
    uint32_t lanes_;
    InOrderPipe pipe_;
    SlotCalendar lanes_busy_;
    sc_time last_shaded_;
    TileCoverage cov_;             // coverage after discard of the tile being forwarded
    std::vector<uint32_t> words_;  // depth output words of that tile
    int trace_ = -1;
    uint64_t shaded_ = 0, discarded_ = 0, tiles_late_ = 0, tiles_early_ = 0, tiles_killed_ = 0;
    uint64_t shaded_early_ = 0, shaded_late_ = 0, lane_cycles_ = 0;
};

}  // namespace stochz
