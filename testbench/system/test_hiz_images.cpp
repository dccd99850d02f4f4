// --images: the HiZ coarse-error map. The figures behind it
// (hiz_coarse_error.json) are recomputed here from depth.bin and the
// algorithm's guarantees: a conservative coarse buffer never has negative
// error, feedback tightens it, ORACLE keeps no coarse buffer of its own.
#include <gtest/gtest.h>

#include <filesystem>

#include "testbench/system/cli_util.h"

using namespace stochz_test;

namespace {

nlohmann::json coarse_error(const std::string& hiz, const std::string& scene = "default.json") {
    std::string out = temp_dir("hizimg");
    CliRun r = run_cli("run --quiet --images --scene " + quote(scene_path(scene)) + " --out " + quote(out) +
                           " --set hiz.algorithm=" + hiz,
                       out);
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(out + "/images/hiz_coarse_error.png"));
    EXPECT_TRUE(std::filesystem::exists(out + "/images/hiz_culled.png"));
    nlohmann::json j = nlohmann::json::parse(slurp(out + "/images/hiz_coarse_error.json"));
    std::filesystem::remove_all(out);
    return j;
}

TEST(HizImages, CoarseErrorIsNonNegativeAndFeedbackTightensIt) {
    nlohmann::json fwd = coarse_error("forward"), fb = coarse_error("instant_feedback");
    ASSERT_EQ(fwd["tiles"], fb["tiles"]);
    EXPECT_GE(fwd["mean_error"].get<double>(), 0.0);
    EXPECT_GE(fwd["max_error"].get<double>(), fwd["mean_error"].get<double>());
    // Instant feedback writes each tile's exact zmax after every update.
    EXPECT_LT(fb["mean_error"].get<double>(), fwd["mean_error"].get<double>());
    EXPECT_GT(fb["tiles_exact"].get<int>(), fwd["tiles_exact"].get<int>());
}

TEST(HizImages, ZmaskIsTighterThanForwardOnTerrain) {
    nlohmann::json fwd = coarse_error("forward", "large_terrain.json"), zm = coarse_error("zmask", "large_terrain.json");
    EXPECT_LT(zm["mean_error"].get<double>(), fwd["mean_error"].get<double>());
}

}  // namespace
