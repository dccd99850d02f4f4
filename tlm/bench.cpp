#include "tlm/bench.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "rtl_models/errors.h"
#include "tlm/config.h"

namespace stochz {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct BenchRun {
    std::string name, mode;
    double quantum_ns = 0;
    std::vector<std::string> sets;
    double wall_s = 0;  // whole child process
    json stats;
};

std::vector<double> parse_quanta(const std::string& s) {
    std::vector<double> q;
    size_t p = 0;
    while (p <= s.size()) {
        size_t c = s.find(',', p);
        std::string item = s.substr(p, c == std::string::npos ? std::string::npos : c - p);
        char* end = nullptr;
        double v = std::strtod(item.c_str(), &end);
        if (item.empty() || *end || !(v > 0) || v > 1e9)
            throw input_error("command line", "--quanta", "\"" + item + "\" is not a quantum in ns in (0, 1e9]");
        q.push_back(v);
        if (c == std::string::npos) break;
        p = c + 1;
    }
    return q;
}

std::string fmt(double v, int prec = 3) {
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(prec);
    o << v;
    return o.str();
}

// Runs `/proc/self/exe args...`, output to `log`; returns the exit status.
int run_child(const std::vector<std::string>& args, const std::string& log) {
    std::vector<char*> argv;
    static const char* self = "/proc/self/exe";
    argv.push_back(const_cast<char*>(self));
    for (const auto& s : args) argv.push_back(const_cast<char*>(s.c_str()));
    argv.push_back(nullptr);
    std::cout.flush();
    pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
        int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
            ::dup2(fd, 1);
            ::dup2(fd, 2);
        }
        ::execv(self, argv.data());
        ::_exit(127);
    }
    int st = 0;
    while (::waitpid(pid, &st, 0) < 0) {}
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

std::vector<double> bandwidth_curve(const json& st) {
    std::vector<double> b;
    for (const char* k : {"depth_bytes", "hiz_bytes", "tile_table_bytes"}) {
        const json& s = st["memory"]["series"][k];
        if (b.size() < s.size()) b.resize(s.size(), 0.0);
        for (size_t i = 0; i < s.size(); ++i) b[i] += s[i].get<double>();
    }
    return b;
}

// Sums `k` consecutive bins (a coarser bandwidth curve).
std::vector<double> rebin(const std::vector<double>& c, size_t k) {
    std::vector<double> out((c.size() + k - 1) / k, 0.0);
    for (size_t i = 0; i < c.size(); ++i) out[i / k] += c[i];
    return out;
}

double cull_rate(const json& st) {
    double tested = st["hiz"]["tiles_tested"].get<double>();
    return tested > 0 ? st["hiz"]["tiles_culled"].get<double>() / tested : 0.0;
}

// RMS of the per-bin difference, relative to the reference's RMS (percent).
double rms_error_pct(const std::vector<double>& a, const std::vector<double>& ref) {
    const size_t n = std::max(a.size(), ref.size());
    double d2 = 0, r2 = 0;
    for (size_t i = 0; i < n; ++i) {
        double x = i < a.size() ? a[i] : 0, y = i < ref.size() ? ref[i] : 0;
        d2 += (x - y) * (x - y);
        r2 += y * y;
    }
    return r2 > 0 ? 100.0 * std::sqrt(d2 / r2) : 0.0;
}

// A log-x line chart of wall time and of the errors against quantum.
std::string svg(const std::vector<BenchRun>& runs, const json& rows, const std::string& title,
                const std::string& ref_name) {
    std::vector<double> q, wall, ferr, berr, berr1;
    double functional_wall = -1, at_wall = -1;
    for (size_t i = 0; i < runs.size(); ++i) {
        if (runs[i].mode == "functional") functional_wall = runs[i].wall_s;
        if (runs[i].mode == "at") at_wall = runs[i].wall_s;
        if (runs[i].mode != "lt") continue;
        q.push_back(runs[i].quantum_ns);
        wall.push_back(runs[i].wall_s);
        ferr.push_back(std::fabs(rows[i]["frame_time_error_pct"].get<double>()));
        berr.push_back(rows[i]["bandwidth_rms_error_pct"].get<double>());
        berr1.push_back(rows[i]["bandwidth_rms_error_pct_1pct_bins"].get<double>());
    }
    const int W = 900, H = 360, pw = 380, ph = 250, top = 50;
    std::ostringstream o;
    o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      << "<text x=\"" << W / 2 << "\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">" << title << "</text>\n";
    if (q.empty()) return o.str() + "</svg>\n";
    const double lq0 = std::log10(*std::min_element(q.begin(), q.end())),
                 lq1 = std::max(lq0 + 1, std::log10(*std::max_element(q.begin(), q.end())));
    // Reference levels (a mode without a quantum) are dashed horizontal lines.
    using Levels = std::vector<std::pair<double, std::string>>;
    auto panel = [&](int x0, const std::string& ylabel, std::vector<std::pair<std::vector<double>, std::string>> lines,
                     const Levels& levels) {
        double ymax = 0;
        for (auto& h : levels) ymax = std::max(ymax, h.first);
        for (auto& l : lines)
            for (double v : l.first) ymax = std::max(ymax, v);
        if (ymax <= 0) ymax = 1;
        ymax *= 1.15;
        auto X = [&](double qq) { return x0 + (std::log10(qq) - lq0) / (lq1 - lq0) * pw; };
        auto Y = [&](double v) { return top + ph - v / ymax * ph; };
        o << "<rect x=\"" << x0 << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
          << "\" fill=\"none\" stroke=\"black\"/>\n";
        for (int k = 0; k <= 4; ++k) {
            double v = ymax * k / 4;
            o << "<text x=\"" << x0 - 4 << "\" y=\"" << Y(v) + 4 << "\" text-anchor=\"end\">" << fmt(v, v < 10 ? 2 : 0)
              << "</text>\n";
        }
        for (double qq : q)
            o << "<text x=\"" << X(qq) << "\" y=\"" << top + ph + 16 << "\" text-anchor=\"middle\">" << fmt(qq, 0)
              << "</text>\n";
        o << "<text x=\"" << x0 + pw / 2 << "\" y=\"" << top + ph + 34 << "\" text-anchor=\"middle\">"
          << "LT quantum (ns, log)</text>\n<text x=\"" << x0 << "\" y=\"" << top - 8 << "\">" << ylabel << "</text>\n";
        const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c"};
        int ci = 0, ly = top + 14;
        for (auto& l : lines) {
            o << "<polyline fill=\"none\" stroke=\"" << colours[ci] << "\" stroke-width=\"2\" points=\"";
            for (size_t i = 0; i < q.size(); ++i) o << X(q[i]) << "," << Y(l.first[i]) << " ";
            o << "\"/>\n";
            for (size_t i = 0; i < q.size(); ++i)
                o << "<circle cx=\"" << X(q[i]) << "\" cy=\"" << Y(l.first[i]) << "\" r=\"3\" fill=\"" << colours[ci]
                  << "\"/>\n";
            o << "<text x=\"" << x0 + pw - 6 << "\" y=\"" << ly << "\" text-anchor=\"end\" fill=\"" << colours[ci]
              << "\">" << l.second << "</text>\n";
            ly += 14;
            ++ci;
        }
        for (auto& h : levels) {
            if (h.first <= 0) continue;
            o << "<line x1=\"" << x0 << "\" x2=\"" << x0 + pw << "\" y1=\"" << Y(h.first) << "\" y2=\"" << Y(h.first)
              << "\" stroke=\"gray\" stroke-dasharray=\"4 3\"/>\n<text x=\"" << x0 + 4 << "\" y=\"" << Y(h.first) - 4
              << "\" fill=\"gray\">" << h.second << "</text>\n";
        }
    };
    panel(60, "wall time (s)", {{wall, "lt"}}, Levels{{functional_wall, "functional"}, {at_wall, "at"}});
    panel(500, "error vs " + ref_name + " (%)",
          {{ferr, "|frame time error|"}, {berr, "bandwidth RMS error, 1 us bins"}, {berr1, "bandwidth RMS error, 1% bins"}},
          Levels{});
    o << "</svg>\n";
    return o.str();
}

}  // namespace

int cmd_bench(const BenchArgs& a) {
    const std::vector<double> quanta = parse_quanta(a.quanta);
    fs::create_directories(a.out);
    // Feedback HiZ, so culling depends on timing; the user's --set come after and may override it.
    std::vector<std::string> common = {"run", "--quiet"};
    if (!a.scene.empty()) common.insert(common.end(), {"--scene", a.scene});
    if (!a.config.empty()) common.insert(common.end(), {"--config", a.config});
    if (!a.preset.empty()) common.insert(common.end(), {"--preset", a.preset});
    common.insert(common.end(), {"--set", "hiz.algorithm=feedback", "--set", "timing.bus_order_check=true"});
    for (const auto& s : a.sets) common.insert(common.end(), {"--set", s});

    std::vector<BenchRun> runs;
    runs.push_back({"functional", "functional", 0, {"timing.mode=functional"}, 0, {}});
    for (double q : quanta)
        runs.push_back({"lt_q" + fmt(q, 0), "lt", q,
                        {"timing.mode=lt", "timing.quantum_ns=" + fmt(q, 3), "timing.allow_large_quantum=true"}, 0, {}});
    // The reference: approximately timed (no temporal decoupling, four-phase ports).
    runs.push_back({"at", "at", 0, {"timing.mode=at"}, 0, {}});
    const size_t ref = runs.size() - 1;

    for (auto& r : runs) {
        std::vector<std::string> args = common;
        const std::string dir = (fs::path(a.out) / r.name).string();
        args.insert(args.end(), {"--out", dir});
        for (const auto& s : r.sets) args.insert(args.end(), {"--set", s});
        const std::string log = (fs::path(a.out) / (r.name + ".log")).string();
        auto t0 = std::chrono::steady_clock::now();
        int rc = run_child(args, log);
        r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (rc != 0) {
            std::ifstream f(log);
            std::string line, last;
            while (std::getline(f, line)) if (!line.empty()) last = line;
            std::cerr << "stochz: bench: " << r.name << " failed (exit " << rc << "): " << last << "\n";
            return rc == 2 ? 2 : 1;
        }
        r.stats = read_json_file(dir + "/stats.json");
        if (!a.quiet) std::cerr << "stochz: bench: " << r.name << " done in " << fmt(r.wall_s, 2) << " s\n";
    }

    const json& rs = runs[ref].stats;
    const double ref_ns = rs["frame"]["simulated_ns"].get<double>();
    const std::vector<double> ref_bw = bandwidth_curve(rs);
    const size_t coarse = std::max<size_t>(1, ref_bw.size() / 100);  // bins of ~1% of the frame
    const double ref_cull = cull_rate(rs);
    bool consistent = true;
    json rows = json::array();
    for (auto& r : runs) {
        const json& s = r.stats;
        json row;
        row["name"] = r.name;
        row["mode"] = r.mode;
        row["quantum_ns"] = r.mode == "lt" ? json(r.quantum_ns) : json(nullptr);
        row["wall_s"] = r.wall_s;
        row["frame_wall_s"] = s["frame"]["wall_s"];
        row["simulated_ns"] = s["frame"]["simulated_ns"];
        row["samples_tested"] = s["ztest"]["samples_tested"];
        row["samples_per_s"] = s["ztest"]["samples_tested"].get<double>() / s["frame"]["wall_s"].get<double>();
        row["bytes_total"] = s["memory"]["bytes"]["total"];
        row["hash"] = s["depth_buffer"]["hash"];
        row["cull_rate"] = cull_rate(s);
        row["peak_rss_kb"] = s["frame"].value("peak_rss_kb", 0);
        const bool timed = r.mode != "functional";
        row["frame_time_error_pct"] = timed && ref_ns > 0 ? 100.0 * (s["frame"]["simulated_ns"].get<double>() - ref_ns) / ref_ns : 0.0;
        row["bandwidth_rms_error_pct"] = timed ? rms_error_pct(bandwidth_curve(s), ref_bw) : 0.0;
        // The same at 1% of the reference frame a bin: the shape of the curve
        // without the bin-to-bin jitter of 1 us bins.
        row["bandwidth_rms_error_pct_1pct_bins"] = timed ? rms_error_pct(rebin(bandwidth_curve(s), coarse), rebin(ref_bw, coarse)) : 0.0;
        row["cull_rate_error_pp"] = 100.0 * (cull_rate(s) - ref_cull);
        if (s["depth_buffer"]["hash"] != rs["depth_buffer"]["hash"]) consistent = false;
        rows.push_back(row);
    }
    // Bytes may differ only where culling does (feedback HiZ reacts to timing);
    // the depth buffer never may.
    json out;
    out["scene"] = rs["scene"]["name"];
    out["reference"] = runs[ref].name;
    out["reference_note"] = "timing.mode=at: four-phase AT ports with PEQs, no temporal decoupling (docs/TIMING.md)";
    out["hiz_algorithm"] = rs["config"]["hiz"]["algorithm"];
    out["same_depth_buffer_hash"] = consistent;
    out["runs"] = rows;
    {
        std::ofstream f(fs::path(a.out) / "bench.json");
        f << out.dump(2) << "\n";
    }
    {
        std::ofstream f(fs::path(a.out) / "bench.svg");
        f << svg(runs, rows, "stochz bench: " + rs["scene"]["name"].get<std::string>() + " (hiz.algorithm=" +
                                 rs["config"]["hiz"]["algorithm"].get<std::string>() + ")",
                 runs[ref].name);
    }
    std::printf("scene %s, hiz.algorithm=%s, reference %s\n", rs["scene"]["name"].get<std::string>().c_str(),
                rs["config"]["hiz"]["algorithm"].get<std::string>().c_str(), runs[ref].name.c_str());
    std::printf("%-12s %10s %9s %13s %10s %11s %13s %10s %9s\n", "run", "quantum_ns", "wall_s", "simulated_ms",
                "frame_err%", "bw_rms_err%", "bw_rms_1%bin", "cull_rate", "cull_err");
    for (const auto& row : rows) {
        const bool lt = row["mode"] == "lt";
        std::printf("%-12s %10s %9.3f %13.4f %10s %11s %13s %10.4f %9s\n", row["name"].get<std::string>().c_str(),
                    lt ? fmt(row["quantum_ns"].get<double>(), 0).c_str() : "-", row["wall_s"].get<double>(),
                    row["simulated_ns"].get<double>() / 1e6,
                    row["mode"] == "functional" ? "-" : fmt(row["frame_time_error_pct"].get<double>(), 3).c_str(),
                    row["mode"] == "functional" ? "-" : fmt(row["bandwidth_rms_error_pct"].get<double>(), 3).c_str(),
                    row["mode"] == "functional" ? "-" : fmt(row["bandwidth_rms_error_pct_1pct_bins"].get<double>(), 3).c_str(),
                    row["cull_rate"].get<double>(), fmt(row["cull_rate_error_pp"].get<double>(), 3).c_str());
    }
    std::printf("depth buffer hash %s in every run; bench.json and bench.svg in %s/\n",
                consistent ? "the same" : "DIFFERS", a.out.c_str());
    if (!consistent) {
        std::cerr << "stochz: bench: the depth buffer differs between timing modes (a model bug)\n";
        return 1;
    }
    return 0;
}

}  // namespace stochz
