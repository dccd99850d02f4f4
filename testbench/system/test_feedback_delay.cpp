// The feedback delay HiZ observes (hiz.feedback_observed.*): measured from
// each tile's HiZ test to its feedback message being applied, in tiles HiZ
// processed meanwhile. It must include the tile FIFO delay asked for, grow
// with the pipeline's own latency, and be zero for INSTANT FEEDBACK.
#include <gtest/gtest.h>

#include <filesystem>

#include "testbench/system/cli_util.h"

using namespace stochz_test;

namespace {

nlohmann::json observed(const std::string& sets) {
    std::string out = temp_dir("fbdelay");
    CliRun r = run_cli("run --quiet --scene " + quote(scene_path("large_terrain.json")) + " --out " + quote(out) +
                           " --set scene.width=480 --set scene.height=270 " + sets,
                       out);
    EXPECT_EQ(r.rc, 0) << r.err;
    std::filesystem::remove_all(out);
    return r.stats["hiz"];
}

TEST(FeedbackDelay, ObservedDelayIncludesTheFifoAndThePipelineLatency) {
    nlohmann::json inst = observed("--set hiz.algorithm=instant_feedback");
    ASSERT_TRUE(inst.contains("feedback_observed")) << inst.dump();
    EXPECT_EQ(inst["feedback_observed"]["delay_tiles_max"], 0);
    EXPECT_GT(inst["feedback_observed"]["messages"].get<uint64_t>(), 0u);

    nlohmann::json fb = observed("--set hiz.algorithm=feedback");
    nlohmann::json fifo = observed("--set hiz.algorithm=feedback --set hiz.feedback_delay_tiles=300");
    nlohmann::json slow = observed("--set hiz.algorithm=feedback --set memory.latency_ns=2000");
    const double base = fb["feedback_observed"]["delay_tiles_mean"].get<double>();
    EXPECT_GT(base, 0.0) << "the depth unit's own latency delays feedback";
    EXPECT_GE(fifo["feedback_observed"]["delay_tiles_p50"].get<uint64_t>(), 300u);
    EXPECT_GT(slow["feedback_observed"]["delay_tiles_mean"].get<double>(), base)
        << "slower memory, later feedback";
    EXPECT_GT(slow["feedback_observed"]["delay_ns_mean"].get<double>(),
              fb["feedback_observed"]["delay_ns_mean"].get<double>());
}

}  // namespace
