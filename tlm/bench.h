// `stochz bench`: one scene in every timing mode, each run a child process of
// this binary (SystemC elaborates once a process), compared against the most
// accurate mode's reference. Writes bench.json and bench.svg (docs/TIMING.md).
#pragma once
#include <string>
#include <vector>

namespace stochz {

struct BenchArgs {
    std::string scene, config, preset, out, quanta;
    std::vector<std::string> sets;
    bool quiet = false;
};

int cmd_bench(const BenchArgs& a);

}  // namespace stochz
