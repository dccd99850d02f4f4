// `stochz validate --points`, the sweep's dry run (docs/SWEEPS.md): each point's
// resolved configuration must be the one `stochz run` of the same arguments
// reports in stats.json, and each bad point or scene an error line of its own.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <vector>

#include "testbench/system/cli_util.h"

using namespace stochz_test;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
json run_config(const std::string& args) {
    std::string out = temp_dir("vp-run");
    CliRun r = run_cli("run --quiet --out " + out + " " + args, out);
    EXPECT_EQ(r.rc, 0) << args << ": " << r.err;
    fs::remove_all(out);
    return r.stats.value("config", json());
}
}  // namespace

TEST(ValidatePoints, ResolvesEveryPointAsRunDoesAndReportsEachError) {
    const std::string dir = temp_dir("vp");
    fs::create_directories(dir);
    const json spec = {
        {"scenes", {"default", dir + "/no_such_scene.json"}},
        {"points",
         {{{"sets", {"cache.depth.size_kb=16", "hiz.algorithm=\"zmask\""}}},
          {{"sets", {"cache.depth.size_kb=0"}}},
          {{"preset", "paper1_do_pre"}, {"sets", json::array()}},
          {{"preset", "no_such_preset"}},
          // The quantum rule lowers the quantum to the feedback loop when none is given.
          {{"sets", {"hiz.algorithm=\"feedback\"", "hiz.feedback_latency_ns=100"}}},
          {{"sets", {"cache.dept.size_kb=8"}}}}}};
    const std::string file = dir + "/points.json";
    std::ofstream(file) << spec.dump();
    CliRun r = run_cli("validate --points " + quote(file));
    ASSERT_EQ(r.rc, 0) << r.err;
    std::vector<json> lines;
    std::istringstream in(r.out);
    for (std::string l; std::getline(in, l);) lines.push_back(json::parse(l));
    ASSERT_EQ(lines.size(), 8u) << r.out;

    EXPECT_EQ(lines[0]["scene"], 0);
    EXPECT_EQ(lines[0]["name"], "default");
    EXPECT_EQ(lines[0]["width"], 320);
    EXPECT_FALSE(lines[0].contains("error"));
    EXPECT_EQ(lines[1]["scene"], 1);
    EXPECT_NE(lines[1].value("error", "").find("no_such_scene.json"), std::string::npos) << lines[1];

    EXPECT_EQ(lines[2]["point"], 0);
    EXPECT_EQ(lines[2]["config"], run_config("--set cache.depth.size_kb=16 --set hiz.algorithm=zmask"));
    EXPECT_NE(lines[3].value("error", "").find("cache.depth.size_kb: value 0 out of range"), std::string::npos) << lines[3];
    EXPECT_EQ(lines[4]["config"], run_config("--preset paper1_do_pre"));
    EXPECT_NE(lines[5].value("error", "").find("unknown preset"), std::string::npos) << lines[5];
    const json fb = run_config("--set hiz.algorithm=feedback --set hiz.feedback_latency_ns=100");
    EXPECT_EQ(lines[6]["config"], fb);
    EXPECT_LT(fb["timing"]["quantum_ns"].get<double>(), 1000.0);
    EXPECT_NE(lines[7].value("error", "").find("cache.dept: unknown configuration key"), std::string::npos) << lines[7];

    CliRun bad = run_cli("validate --points " + quote(dir + "/missing.json"));
    EXPECT_EQ(bad.rc, 2);
    EXPECT_NE(bad.err.find("missing.json"), std::string::npos);
    fs::remove_all(dir);
}
