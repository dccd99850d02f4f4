// hiz.feedback_trigger=eviction (issue 5): the depth unit sends a tile's exact
// bounds to HiZ when the depth cache evicts a line of the tile, instead of
// after every update. Every coarse decision is replayed against the exact
// buffer (hiz_replay.h), depth_buffer.hash equals hiz.algorithm=none, RAW and
// with pre- and post-cache codecs; the message count follows the depth
// cache's size; the default (update) is unchanged.
#include <gtest/gtest.h>

#include "testbench/system/hiz_replay.h"

using namespace stochz;
using namespace hiz_replay;

namespace {

const std::vector<std::string> kEvict = {"hiz.algorithm=feedback", "hiz.feedback_trigger=eviction"};
const std::vector<std::string> kEvictInstant = {"hiz.algorithm=instant_feedback", "hiz.feedback_trigger=eviction"};
const std::vector<std::string> kPre = {"codec.name=depth_offset", "codec.placement=pre"};
const std::vector<std::string> kPost = {"codec.name=depth_offset", "codec.placement=post"};
const std::vector<std::string> kSmallCache = {"cache.depth.size_kb=2"};

nlohmann::json cli_stats(const std::string& scene, const std::string& sets) {
    std::string out = stochz_test::temp_dir("fbevict");
    stochz_test::CliRun r = stochz_test::run_cli("run --quiet --scene " + stochz_test::quote(stochz_test::scene_path(scene)) +
                                                     " --out " + stochz_test::quote(out) + " " + sets,
                                                 out);
    EXPECT_EQ(r.rc, 0) << r.err;
    std::filesystem::remove_all(out);
    return r.stats;
}

uint64_t messages(const nlohmann::json& s) { return s["hiz"]["feedback_messages"].get<uint64_t>(); }
double culled(const nlohmann::json& s) { return s["hiz"]["culled_16"].get<double>(); }

}  // namespace

#define EVICT_CASE(name, scene, fmt, ...) \
    TEST(FeedbackEviction, name) { replay({#scene, DepthFormat::fmt, __VA_ARGS__}); }

EVICT_CASE(default_feedback, default, Unorm24, kEvict)
EVICT_CASE(default_instant_feedback, default, Unorm24, kEvictInstant)
EVICT_CASE(default_feedback_2kb, default, Unorm24, with(kEvict, kSmallCache))
EVICT_CASE(large_terrain_feedback, large_terrain, Float32, with(kEvict, kSmall))
EVICT_CASE(large_terrain_feedback_2kb, large_terrain, Unorm24, with(with(kEvict, kSmall), kSmallCache))
EVICT_CASE(large_terrain_instant_feedback_2kb, large_terrain, Unorm24, with(with(kEvictInstant, kSmall), kSmallCache))
EVICT_CASE(render_states_feedback, render_states, Float32Complementary, with(kEvict, kSmallCache))
EVICT_CASE(render_states_instant_feedback, render_states, Unorm24, kEvictInstant)
EVICT_CASE(chess_motion_feedback, chess_motion, Unorm24, with(with(kEvict, kSmall), kSmallCache))
EVICT_CASE(spheres_motion_instant_feedback, spheres_motion, Unorm24, with(kEvictInstant, kSmall))
// A pre-cache codec (compressed tiles in the cache) and a post-cache one
// (a cache line is a whole tile).
EVICT_CASE(default_feedback_pre_cache, default, Unorm24, with(with(kEvict, kPre), kSmallCache))
EVICT_CASE(large_terrain_feedback_pre_cache, large_terrain, Unorm24, with(with(with(kEvict, kSmall), kPre), kSmallCache))
EVICT_CASE(render_states_instant_feedback_pre_cache, render_states, Unorm24, with(with(kEvictInstant, kPre), kSmallCache))
EVICT_CASE(default_feedback_post_cache, default, Unorm24, with(with(kEvict, kPost), kSmallCache))
EVICT_CASE(large_terrain_feedback_post_cache, large_terrain, Unorm24, with(with(with(kEvict, kSmall), kPost), kSmallCache))
EVICT_CASE(chess_motion_instant_feedback_post_cache, chess_motion, Unorm24, with(with(kEvictInstant, kSmall), kPost))

// The message count follows evictions: a small depth cache sends many and
// culls more than FORWARD; a cache holding the whole frame sends (almost)
// none, so HiZ is left with about FORWARD's bounds.
TEST(FeedbackEviction, MessagesFollowTheDepthCacheSize) {
    const std::string win = "--set scene.width=480 --set scene.height=270 ";
    nlohmann::json fwd = cli_stats("large_terrain.json", win + "--set hiz.algorithm=forward --set cache.depth.size_kb=2");
    nlohmann::json upd = cli_stats("large_terrain.json", win + "--set hiz.algorithm=feedback --set cache.depth.size_kb=2");
    nlohmann::json small = cli_stats("large_terrain.json", win + "--set hiz.algorithm=feedback --set hiz.feedback_trigger=eviction "
                                                                 "--set cache.depth.size_kb=2");
    nlohmann::json huge = cli_stats("large_terrain.json", win + "--set hiz.algorithm=feedback --set hiz.feedback_trigger=eviction "
                                                                "--set cache.depth.size_kb=4096");
    EXPECT_GT(messages(small), 0u);
    EXPECT_LT(messages(small), messages(upd)) << "one message per eviction of a written tile, not per update";
    EXPECT_LE(messages(small), small["cache"]["depth"]["evictions"].get<uint64_t>());
    EXPECT_GT(culled(small), culled(fwd));
    EXPECT_LE(messages(huge) * 100, messages(small)) << "a cache holding the frame evicts (almost) nothing";
    EXPECT_LT(culled(huge), culled(small));
    EXPECT_GE(culled(huge), culled(fwd));
    EXPECT_GT(huge["ztest"]["feedback_unsent_at_end"].get<uint64_t>(), 0u) << "the end-of-frame flush sends nothing";
    EXPECT_EQ(small["depth_buffer"]["hash"], fwd["depth_buffer"]["hash"]);
    EXPECT_EQ(huge["depth_buffer"]["hash"], fwd["depth_buffer"]["hash"]);
}

// hiz.feedback_trigger=update is the default and today's behaviour.
TEST(FeedbackEviction, UpdateTriggerIsTheDefault) {
    for (const char* alg : {"feedback", "instant_feedback"}) {
        const std::string a = std::string("--set hiz.algorithm=") + alg;
        nlohmann::json def = cli_stats("default.json", a);
        nlohmann::json upd = cli_stats("default.json", a + " --set hiz.feedback_trigger=update");
        EXPECT_EQ(def["hiz"], upd["hiz"]) << alg;
        EXPECT_EQ(def["ztest"], upd["ztest"]) << alg;
        EXPECT_EQ(def["cache"], upd["cache"]) << alg;
        EXPECT_EQ(def["frame"]["simulated_ns"], upd["frame"]["simulated_ns"]) << alg;
        EXPECT_EQ(def["memory"], upd["memory"]) << alg;
        EXPECT_EQ(def["depth_buffer"], upd["depth_buffer"]) << alg;
        EXPECT_FALSE(def["ztest"].contains("feedback_unsent_at_end")) << "no new stats on the default path";
        EXPECT_EQ(messages(def), def["ztest"]["feedback_sent"].get<uint64_t>());
    }
}

TEST(FeedbackEviction, BadTriggerNamesTheField) {
    for (const char* args : {"--set hiz.algorithm=forward --set hiz.feedback_trigger=eviction",
                             "--set hiz.algorithm=feedback --set hiz.feedback_trigger=flush"}) {
        std::string out = stochz_test::temp_dir("fbevict-bad");
        stochz_test::CliRun r = stochz_test::run_cli(std::string("run --quiet ") + args + " --out " + out, out);
        EXPECT_EQ(r.rc, 2) << args << ": " << r.err;
        EXPECT_NE(r.err.find("hiz.feedback_trigger"), std::string::npos) << r.err;
        EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
        std::filesystem::remove_all(out);
    }
}
