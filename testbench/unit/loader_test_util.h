// Helpers shared by the scene-loader and animation tests: file checks,
// temp files removed when the test process exits, base64 for data URIs, and
// the one-line InputError expectation.
#pragma once
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "rtl_models/errors.h"

#ifndef STOCHZ_SOURCE_DIR
#error "STOCHZ_SOURCE_DIR must name the repository root"
#endif

namespace loader_test {

inline const std::string kSrc = STOCHZ_SOURCE_DIR;
inline const std::string kScenes = kSrc + "/scenes/";
inline const std::string kAssimp = "/usr/share/assimp/models/glTF2/";  // Debian's assimp-testmodels

inline bool exists(const std::string& p) {
    struct stat st {};
    return ::stat(p.c_str(), &st) == 0;
}

#define SKIP_IF_NO_ASSETS()                                                                   \
    do {                                                                                      \
        if (!::loader_test::exists(::loader_test::kAssimp)) GTEST_SKIP() << "assimp-testmodels not installed"; \
    } while (0)

// Runs fn, expects an InputError whose one-line message contains every needle.
inline void expect_input_error(const std::function<void()>& fn, const std::vector<std::string>& needles) {
    try {
        fn();
        ADD_FAILURE() << "no InputError; expected one containing \"" << (needles.empty() ? "" : needles[0]) << "\"";
    } catch (const stochz::InputError& e) {
        const std::string m = e.what();
        EXPECT_EQ(m.find('\n'), std::string::npos) << m;
        EXPECT_EQ(m.find('\r'), std::string::npos) << m;
        for (const auto& n : needles) EXPECT_NE(m.find(n), std::string::npos) << "message: " << m << "\nmissing: " << n;
    } catch (const std::exception& e) {
        ADD_FAILURE() << "wrong exception type: " << e.what();
    }
}

struct TempFiles {
    std::set<std::string> paths;
    ~TempFiles() {
        for (const auto& p : paths) std::remove(p.c_str());
    }
};
inline TempFiles g_temp_files;

// Writes `text` to a temp file named prefix_<pid>_name; removed at exit.
inline std::string write_temp_file(const std::string& prefix, const std::string& name, const std::string& text) {
    const std::string p = ::testing::TempDir() + prefix + "_" + std::to_string(::getpid()) + "_" + name;
    std::ofstream(p, std::ios::binary) << text;
    g_temp_files.paths.insert(p);
    return p;
}

inline std::string base64(const std::string& in) {
    static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    size_t i = 0;
    for (; i + 2 < in.size(); i += 3) {
        const uint32_t v = uint32_t(uint8_t(in[i])) << 16 | uint32_t(uint8_t(in[i + 1])) << 8 | uint8_t(in[i + 2]);
        out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], t[v & 63]};
    }
    if (i + 1 == in.size()) {
        const uint32_t v = uint32_t(uint8_t(in[i])) << 16;
        out += {t[v >> 18], t[(v >> 12) & 63], '=', '='};
    } else if (i + 2 == in.size()) {
        const uint32_t v = uint32_t(uint8_t(in[i])) << 16 | uint32_t(uint8_t(in[i + 1])) << 8;
        out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], '='};
    }
    return out;
}

}  // namespace loader_test
