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
#include "tlm/sweep_launcher.h"
#include "tlm/watchdog.h"

namespace stochz {

namespace {

const char* kUsage =
    "usage:\n"
    "  stochz run   [--scene FILE] [--config FILE] [--preset NAME] [--set key.path=value ...]\n"
    "               [--out DIR] [--trace vcd|perfetto] [--images] [--dump triangles,samples] [--quiet]\n"
    "               [--capture LINK[,LINK...]|all]\n"
    "  stochz replay --capture DIR|FILE --block NAME [--out DIR] [--set key.path=value ...] [--ignore-times]\n"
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

// Defaults, preset, --config and --set, checked: the resolved configuration.
void load_config(const Args& a, Inputs& in) {
    in.resolved = default_config_json();
    // The same layers over a copy whose quantum is a sentinel tell whether
    // the user chose a quantum at all (the quantum rule, docs/TIMING.md).
    nlohmann::json probe = default_config_json();
    probe["timing"]["quantum_ns"] = -1.0;
    if (!a.preset.empty()) {
        const Preset* p = find_preset(a.preset);
        if (!p) throw input_error("--preset", a.preset, "unknown preset (see `stochz presets`)");
        merge_config(in.resolved, p->patch, "preset " + p->name);
        merge_config(probe, p->patch, "preset " + p->name);
    }
    std::string cfg_file = "<defaults>";
    if (!a.config.empty()) {
        nlohmann::json file = read_json_file(a.config);
        merge_config(in.resolved, file, a.config);
        merge_config(probe, file, a.config);
        cfg_file = a.config;
    }
    for (const auto& s : a.sets) {
        apply_set(in.resolved, s);
        apply_set(probe, s);
    }
    const std::string src = a.sets.empty() ? cfg_file : cfg_file + " + --set";
    in.cfg = parse_config(in.resolved, src);
    // No quantum given: the default 1 us, or the shortest feedback loop if shorter.
    const double loop = shortest_loop_latency_ns(in.cfg);
    if (probe["timing"]["quantum_ns"].get<double>() < 0 && loop > 0 && in.cfg.timing.quantum_ns > loop) {
        in.resolved["timing"]["quantum_ns"] = loop;
        in.cfg.timing.quantum_ns = loop;
    }
    check_quantum_rule(in.cfg, src);
    if (!a.trace.empty()) {
        if (a.trace != "vcd" && a.trace != "perfetto")
            throw input_error("command line", "--trace", "unknown value \"" + a.trace + "\" (expected vcd | perfetto)");
        if (in.cfg.timing.mode == "functional")
            throw input_error("command line", "--trace", "a functional run has no simulated time to trace (use timing.mode=lt)");
    }
}

Inputs load_inputs(const Args& a) {
    Inputs in;
    load_config(a, in);
    in.scene = a.scene.empty() ? default_scene() : load_scene_file(a.scene);
    in.scene = resolve_scene_size(in.scene, in.cfg);
    return in;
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
