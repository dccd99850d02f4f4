// Runs the stochz binary as a user would and captures exit code, stdout,
// stderr and the stats.json it wrote.
#pragma once
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

namespace stochz_test {

struct CliRun {
    int rc = -1;
    std::string out, err;
    nlohmann::json stats;
};

inline std::string slurp(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

inline std::string quote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

inline std::string temp_dir(const std::string& tag) {
    static int n = 0;
    auto p = std::filesystem::temp_directory_path() /
             ("stochz-test-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(n++));
    std::filesystem::remove_all(p);
    return p.string();
}

// args: everything after the binary name. out_dir receives outputs when the command writes any.
inline CliRun run_cli(const std::string& args, const std::string& out_dir = "") {
    std::string base = temp_dir("io");
    std::filesystem::create_directories(base);
    std::string cmd = std::string(STOCHZ_BINARY) + " " + args + " >" + base + "/stdout 2>" + base + "/stderr </dev/null";
    int st = std::system(cmd.c_str());
    CliRun r;
    r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    r.out = slurp(base + "/stdout");
    r.err = slurp(base + "/stderr");
    if (!out_dir.empty() && std::filesystem::exists(out_dir + "/stats.json"))
        r.stats = nlohmann::json::parse(slurp(out_dir + "/stats.json"));
    std::filesystem::remove_all(base);
    return r;
}

inline std::string scene_path(const std::string& name) {
    return std::string(STOCHZ_SOURCE_DIR) + "/scenes/" + name;
}

}  // namespace stochz_test
