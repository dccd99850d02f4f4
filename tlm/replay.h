// `stochz replay --capture DIR|FILE --block NAME [--out DIR] [--set k=v ...]
// [--ignore-times]` (docs/VERIFICATION.md): instantiates one block of the
// system top alone in a harness, with the configuration the capture was made
// with (plus the --set overrides), and
//   - drives the block's inputs from the recorded transactions on its
//     inbound links, each at its recorded kernel time with its recorded
//     annotated delay, in the recorded order;
//   - answers the block's own requests on its outbound links from the
//     recorded responses (data, status, returned delay), delivering the
//     inbound transactions that happened inside such a call before it returns;
//   - compares every transaction the block makes, and every response it
//     gives, field by field with the recorded one.
// The first divergence (simulated time, link, transaction number, field,
// expected, actual) ends the replay: exit 1. All match: exit 0. A bad,
// truncated or corrupt capture: exit 2 with one line.
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "tlm/capture_format.h"

namespace stochz {

struct ReplayOptions {
    std::string capture;  // a folder of .stzcap files, or one file
    std::string block;    // instance name in the top (CONTRACT.md)
    std::string out;      // when set: OUT/replay.json
    std::vector<std::string> sets;  // config overrides for the replayed block
    bool ignore_times = false;      // compare data only (an RTL core with its own latency)
    bool quiet = false;
};

struct Divergence {
    bool found = false;
    uint64_t time = 0;      // kernel time units of the transaction (its arrival: now + delay in)
    std::string link;
    uint64_t index = 0;     // transaction number on the link, from 0
    std::string op;         // b_transport, transport_dbg, flush, load, ...
    std::string where;      // "request" (what the block sent) or "response" (what it answered)
    std::string field, expected, actual;
    std::string text() const;  // the one-line report
};

struct ReplayResult {
    std::string block;
    Divergence first;
    uint64_t driven = 0;    // inbound transactions delivered to the block
    uint64_t compared = 0;  // transactions and responses compared
    std::map<std::string, uint64_t> per_link;  // transactions replayed per link
    nlohmann::json json() const;
};

// Test hook (compiled into a test binary): sees every actual request of the
// block under test before it is compared, and may change it (a fault planted
// at the block's output port). Bytes are the request's encoding (capture_links.h).
using ReplayTamper = std::function<void(const std::string& link, uint64_t index, capfmt::Bytes& request)>;

// Runs the replay in this process (SystemC elaborates once: call it at most
// once a process). Throws InputError for a bad capture or block name.
ReplayResult replay_block(const ReplayOptions& opt, const ReplayTamper& tamper = nullptr);

// The CLI verb: prints the result, writes OUT/replay.json; exit 0 / 1.
int cmd_replay(const ReplayOptions& opt);

// The links of `block` in a configuration (inbound: it is the target; outbound: the initiator).
struct BlockLinks {
    std::vector<std::string> inbound, outbound;
};
struct Config;
BlockLinks block_links(const Config& cfg, const std::string& block);
const std::vector<std::string>& replayable_blocks();

}  // namespace stochz
