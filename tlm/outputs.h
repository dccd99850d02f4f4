// Files a run writes into --out (CONTRACT.md): stats.json, depth.bin,
// depth.json, images/, triangles.bin/.json, samples.bin. Everything is
// written into a staging directory first and moved into place at the end, so
// a failed run leaves nothing partial behind.
#pragma once
#include <string>

#include "rtl_models/scene.h"
#include "tlm/config.h"
#include "tlm/system.h"

namespace stochz {

struct OutputOptions {
    std::string dir = "out";
    bool images = false;
    bool dump_triangles = false;
    bool dump_samples = false;
    bool trace = false;  // trace.json (Chrome trace event format, for Perfetto)
};

void write_outputs(const OutputOptions& o, const Scene& scene, const Config& cfg, const FrameResult& r);

// The one-paragraph summary `stochz run` prints.
std::string human_summary(const FrameResult& r);

}  // namespace stochz
