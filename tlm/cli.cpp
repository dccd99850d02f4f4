#include "tlm/cli.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <iostream>
#include <string>
#include <unistd.h>
#include <vector>

#include <systemc>

#include "rtl_models/errors.h"
#include "rtl_models/scene.h"
#include "tlm/config.h"
#include "tlm/outputs.h"
#include "tlm/bench.h"
#include "tlm/capture.h"
#include "tlm/replay.h"
#include "tlm/system.h"
#include "tlm/view.h"
#include "tlm/sweep_launcher.h"
#include "tlm/watchdog.h"

namespace stochz {

namespace {

const char* kUsage =
    "usage:\n"
    "  stochz run   [--scene FILE] [--config FILE] [--preset NAME] [--set key.path=value ...]\n"
    "               [--out DIR] [--trace vcd|perfetto] [--images] [--dump triangles,samples] [--record] [--quiet]\n"
    "               [--capture LINK[,LINK...]|all]\n"
    "  stochz replay --capture DIR|FILE --block NAME [--out DIR] [--set key.path=value ...] [--ignore-times]\n"
    "  stochz view  OUTDIR [--compare OUTDIR2] [--serve] [--port N]\n"
    "  stochz bench [--scene FILE] [--quanta 10,100,1000,10000] [--out DIR] [--config FILE] [--preset NAME]\n"
    "               [--set key.path=value ...]\n"
    "  stochz presets\n"
    "  stochz validate --scene FILE [--config FILE] [--preset NAME] [--set key.path=value ...]\n"
    "  stochz validate --points FILE   # a sweep's points checked at once, one JSON line each (docs/SWEEPS.md)\n"
    "  stochz sweep SPEC --out DIR [--workers N] [--scheduler tcp://HOST:PORT] [--dry-run]\n"
    "  stochz sweep plot DIR --x KEY --y METRIC [--by KEY] [--pareto METRIC2]\n"
    "  stochz --version\n";

struct Args {
    std::string cmd, scene, config, preset, out = "out", trace, quanta, points;
    std::vector<std::string> sets, capture;
    std::string capture_path, block;
    bool ignore_times = false;
    bool images = false, quiet = false, dump_triangles = false, dump_samples = false;
    bool record = false;                      // run --record
    std::string view_dir, compare, port;      // view OUTDIR [--compare OUTDIR2] [--serve] [--port N]
    bool serve = false;
};

Args parse_args(int argc, char** argv) {
    Args a;
    if (argc < 2) throw input_error("command line", "", "missing command (see stochz --help)");
    a.cmd = argv[1];
    for (int i = 2; i < argc; ++i) {
        std::string k = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc) throw input_error("command line", k, "expects a value");
            return argv[++i];
        };
        if (k == "--scene") a.scene = value();
        else if (k == "--config") a.config = value();
        else if (k == "--preset") a.preset = value();
        else if (k == "--set") a.sets.push_back(value());
        else if (k == "--out") a.out = value();
        else if (k == "--trace") a.trace = value();
        else if (k == "--quanta" && a.cmd == "bench") a.quanta = value();
        else if (k == "--points" && a.cmd == "validate") a.points = value();
        else if (k == "--images") a.images = true;
        else if (k == "--record" && a.cmd == "run") a.record = true;
        else if (k == "--compare" && a.cmd == "view") a.compare = value();
        else if (k == "--serve" && a.cmd == "view") a.serve = true;
        else if (k == "--port" && a.cmd == "view") a.port = value();
        else if (a.cmd == "view" && !k.empty() && k[0] != '-' && a.view_dir.empty()) a.view_dir = k;
        else if (k == "--capture" && a.cmd == "replay") a.capture_path = value();
        else if (k == "--capture") {
            std::string v = value();
            size_t s = 0;
            while (s <= v.size()) {
                size_t c = v.find(',', s);
                std::string item = v.substr(s, c == std::string::npos ? std::string::npos : c - s);
                if (item.empty()) throw input_error("command line", "--capture", "empty link name in \"" + v + "\"");
                a.capture.push_back(item);
                if (c == std::string::npos) break;
                s = c + 1;
            }
        } else if (k == "--block" && a.cmd == "replay") a.block = value();
        else if (k == "--ignore-times" && a.cmd == "replay") a.ignore_times = true;
        else if (k == "--quiet") a.quiet = true;
        else if (k == "--dump") {
            std::string v = value();
            size_t s = 0;
            while (s <= v.size()) {
                size_t c = v.find(',', s);
                std::string item = v.substr(s, c == std::string::npos ? std::string::npos : c - s);
                if (item == "triangles") a.dump_triangles = true;
                else if (item == "samples") a.dump_samples = true;
                else throw input_error("command line", "--dump", "unknown item \"" + item + "\" (expected triangles,samples)");
                if (c == std::string::npos) break;
                s = c + 1;
            }
        } else throw input_error("command line", k, "unknown option");
    }
    return a;
}

struct Inputs {
    Scene scene;
    Config cfg;
    nlohmann::json resolved;
};

// Defaults, preset, --config and --set, checked: the resolved configuration
// (the library's layering, resolve_config, docs/LIBRARY.md).
void load_config(const Args& a, Inputs& in) {
    ResolvedConfig rc = resolve_config(a.preset, a.config, a.sets);
    in.cfg = rc.cfg;
    in.resolved = std::move(rc.json);
    if (!a.trace.empty()) {
        if (a.trace != "vcd" && a.trace != "perfetto")
            throw input_error("command line", "--trace", "unknown value \"" + a.trace + "\" (expected vcd | perfetto)");
        if (in.cfg.timing.mode == "functional")
            throw input_error("command line", "--trace", "a functional run has no simulated time to trace (use timing.mode=lt)");
    }
    if (a.record && in.cfg.timing.mode == "functional")
        throw input_error("command line", "--record", "a functional run has no simulated time to record (use timing.mode=lt)");
    if (a.record && in.cfg.timing.mode == "at")
        throw input_error("command line", "--record", "timing.mode=at is not recorded yet (use timing.mode=lt, the default)");
}

Inputs load_inputs(const Args& a) {
    Inputs in;
    load_config(a, in);
    in.scene = a.scene.empty() ? default_scene() : load_scene_file(a.scene);
    in.scene = resolve_scene_size(in.scene, in.cfg);
    return in;
}

// The log is written while the frame runs, beside nothing in --out: a failed
// run leaves no partial output (write_outputs moves it into place).
std::string record_temp_path(const std::string& out) {
    std::error_code ec;
    std::filesystem::path dir = std::filesystem::temp_directory_path(ec);
    if (ec) dir = ".";
    std::string name = std::filesystem::path(out).filename().string();
    if (name.empty() || name == "." || name == "..") name = "out";
    return (dir / ("stochz-record-" + name + "-" + std::to_string(::getpid()) + ".bin")).string();
}

// `stochz validate --points FILE`: the dry run of a sweep (python/stochz_sweep).
// FILE is {"scenes": ["default" | path, ...], "points": [{"preset": NAME, "sets":
// ["key.path=value", ...]}, ...]}; each scene is loaded once and each point's
// configuration resolved exactly as `run` would, and one JSON line is printed per
// scene ({"scene": i, ...} or {"scene": i, "error": "..."}) and per point
// ({"point": j, "config": {...}} or {"point": j, "error": "..."}), so the sweep
// can name the spec entry at fault and hash the configuration that will run.
int cmd_validate_points(const std::string& file) {
    const nlohmann::json spec = read_json_file(file);
    if (!spec.is_object() || !spec.contains("scenes") || !spec["scenes"].is_array() ||
        !spec.contains("points") || !spec["points"].is_array())
        throw input_error(file, "<root>", "expected {\"scenes\": [...], \"points\": [...]}");
    const auto& scenes = spec["scenes"];
    for (size_t i = 0; i < scenes.size(); ++i) {
        nlohmann::json line{{"scene", i}};
        try {
            if (!scenes[i].is_string()) throw input_error(file, "scenes[" + std::to_string(i) + "]", "expected a string");
            const std::string s = scenes[i].get<std::string>();
            Scene sc = s == "default" ? default_scene() : load_scene_file(s);
            line["name"] = sc.name;
            line["triangles"] = sc.triangle_count();
            line["width"] = sc.width;
            line["height"] = sc.height;
        } catch (const InputError& e) {
            line["error"] = e.what();
        }
        std::cout << line.dump() << "\n";
    }
    const auto& points = spec["points"];
    for (size_t j = 0; j < points.size(); ++j) {
        nlohmann::json line{{"point", j}};
        try {
            const std::string at = "points[" + std::to_string(j) + "]";
            const auto& p = points[j];
            if (!p.is_object()) throw input_error(file, at, "expected an object");
            Args a;
            if (p.contains("preset")) {
                if (!p["preset"].is_string()) throw input_error(file, at + ".preset", "expected a string");
                a.preset = p["preset"].get<std::string>();
            }
            if (p.contains("sets")) {
                if (!p["sets"].is_array()) throw input_error(file, at + ".sets", "expected a list of strings");
                for (const auto& s : p["sets"]) {
                    if (!s.is_string()) throw input_error(file, at + ".sets", "expected a list of strings");
                    a.sets.push_back(s.get<std::string>());
                }
            }
            Inputs in;
            load_config(a, in);
            line["config"] = in.resolved;
        } catch (const InputError& e) {
            line["error"] = e.what();
        }
        std::cout << line.dump() << "\n";
    }
    return 0;
}

int cmd_run(const Args& a) {
    Inputs in = load_inputs(a);
    RunOptions opt;
    opt.keep_triangles = a.dump_triangles;
    opt.progress = !a.quiet && ::isatty(2);
    if (a.trace == "perfetto") opt.trace_max_events = 2000000;
    if (a.trace == "vcd") opt.vcd_max_events = 8000000;
    if (a.record) opt.record_path = record_temp_path(a.out);
    // --capture: the files are written beside --out while the frame runs and
    // moved to OUT/capture/ once everything else is in place (tlm/capture.h).
    std::string staging;
    if (!a.capture.empty()) {
        check_capture_supported(in.cfg);
        std::filesystem::path out(a.out);
        staging = (out.parent_path() / (out.filename().string() + ".capture-partial-" + std::to_string(::getpid()))).string();
        std::filesystem::remove_all(staging);
        opt.capture_dir = staging;
        opt.capture_links = a.capture;
    }
    struct Cleanup {
        std::string dir;
        ~Cleanup() { if (!dir.empty()) { std::error_code ec; std::filesystem::remove_all(dir, ec); } }
    } cleanup{staging};
    FrameResult r;
    try {
        r = run_frame(in.scene, in.cfg, in.resolved, opt);
    } catch (const StallError&) {
        if (!staging.empty()) { std::error_code ec; std::filesystem::remove_all(staging, ec); }  // the stall path exits without unwinding
        throw;
    }
    OutputOptions o;
    o.dir = a.out;
    o.images = a.images;
    o.dump_triangles = a.dump_triangles;
    o.dump_samples = a.dump_samples;
    o.trace = a.trace == "perfetto";
    write_outputs(o, in.scene, in.cfg, r);
    if (!staging.empty()) {
        const std::filesystem::path dst = std::filesystem::path(a.out) / "capture";
        std::filesystem::remove_all(dst);
        std::filesystem::rename(staging, dst);
    }
    if (a.trace == "vcd") {
        FILE* f = std::fopen((a.out + "/trace.vcd").c_str(), "wb");
        if (!f || std::fwrite(r.vcd.data(), 1, r.vcd.size(), f) != r.vcd.size() || std::fclose(f) != 0)
            throw std::runtime_error("cannot write " + a.out + "/trace.vcd");
    }
    if (!a.quiet) std::cout << human_summary(r) << "  outputs in " << a.out << "/\n";
    return 0;
}

int cmd_view(const Args& a) {
    if (a.view_dir.empty()) throw input_error("command line", "view", "needs OUTDIR (the --out of a stochz run --record)");
    ViewArgs v;
    v.dir = a.view_dir;
    v.compare = a.compare;
    v.serve = a.serve;
    if (!a.port.empty()) {
        char* end = nullptr;
        const long p = std::strtol(a.port.c_str(), &end, 10);
        if (!end || *end || p < 1 || p > 65535) throw input_error("command line", "--port", "expects a port number 1-65535");
        v.port = int(p);
    }
    const std::string index = write_view(v);
    if (!a.quiet) std::cout << "viewer: " << index << " (opens from disk; no server or network needed)\n";
    if (v.serve) serve_directory(v.dir + "/view", v.port);
    return 0;
}

}  // namespace

int cli_main(int argc, char** argv) {
    sc_core::sc_report_handler::set_actions(sc_core::SC_FATAL, sc_core::SC_DISPLAY | sc_core::SC_THROW);
    sc_core::sc_report_handler::set_actions(sc_core::SC_ERROR, sc_core::SC_DISPLAY | sc_core::SC_THROW);
    try {
        if (argc >= 2 && (std::string(argv[1]) == "--version" || std::string(argv[1]) == "version")) {
            std::cout << "stochz " << STOCHZ_VERSION << " (SystemC " << sc_core::sc_release() << ")\n";
            return 0;
        }
        if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
            std::cout << kUsage;
            return 0;
        }
        if (argc >= 2 && std::string(argv[1]) == "sweep") return launch_sweep(argc, argv);
        Args a = parse_args(argc, argv);
        if (a.cmd == "presets") {
            for (const auto& p : presets()) std::cout << p.name << "\t" << p.summary << "\n";
            return 0;
        }
        if (a.cmd == "validate") {
            if (!a.points.empty()) return cmd_validate_points(a.points);
            if (a.scene.empty()) throw input_error("command line", "--scene", "validate needs --scene FILE");
            Inputs in = load_inputs(a);
            std::cout << "ok: " << in.scene.name << ", " << in.scene.triangle_count() << " triangles, "
                      << in.scene.width << "x" << in.scene.height << ", " << in.cfg.scene.spp << " spp\n";
            return 0;
        }
        if (a.cmd == "run") return cmd_run(a);
        if (a.cmd == "view") return cmd_view(a);
        if (a.cmd == "replay") {
            if (a.capture_path.empty()) throw input_error("command line", "--capture", "replay needs --capture DIR|FILE");
            if (a.block.empty()) throw input_error("command line", "--block", "replay needs --block NAME");
            ReplayOptions ro;
            ro.capture = a.capture_path;
            ro.block = a.block;
            ro.out = a.out == "out" ? std::string() : a.out;
            ro.sets = a.sets;
            ro.ignore_times = a.ignore_times;
            ro.quiet = a.quiet;
            return cmd_replay(ro);
        }
        if (a.cmd == "bench") {
            BenchArgs b;
            b.scene = a.scene;
            b.config = a.config;
            b.preset = a.preset;
            b.sets = a.sets;
            b.out = a.out == "out" ? "out/bench" : a.out;
            b.quanta = a.quanta.empty() ? "10,100,1000,10000" : a.quanta;
            b.quiet = a.quiet;
            return cmd_bench(b);
        }
        throw input_error("command line", a.cmd, "unknown command (see stochz --help)");
    } catch (const InputError& e) {
        std::string m = e.what();
        for (auto& ch : m) if (ch == '\n' || ch == '\r') ch = ' ';
        std::cerr << "stochz: " << m << "\n";
        return 2;
    } catch (const StallError& e) {
        std::cerr << "stochz: " << e.what() << "\n";
        std::cerr.flush();
        std::_Exit(1);  // the stalled kernel and its suspended threads are not torn down
    } catch (const std::exception& e) {
        std::cerr << "stochz: internal error: " << e.what() << "\n";
        return 1;
    }
}

}  // namespace stochz
