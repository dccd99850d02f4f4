// Example 3: two depth pipelines sharing one bus and memory.
//
//   shared_memory [SCENE_B] [--set key.path=value ...]
//
// Pipeline A renders the embedded default scene, pipeline B the same scene
// from the other side (or SCENE_B, a glTF or scene JSON, at 400x300). In one
// simulation each also renders alone on a MemorySystem of its own, so the
// example compares, frame by frame: the shared frames must be bit-identical
// to the alone ones and take longer (the bus is busy with the other's
// traffic). Exits 1 otherwise.
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include <stochz/stochz.h>
#include <systemc>

int sc_main(int argc, char** argv) {
    std::string scene_file;
    std::vector<std::string> sets;
    for (int i = 1; i < argc; ++i) {
        if (std::string(argv[i]) == "--set" && i + 1 < argc) sets.push_back(argv[++i]);
        else scene_file = argv[i];
    }
    try {
        const stochz::ResolvedConfig rc = stochz::resolve_config("", "", sets);
        const stochz::Config& cfg = rc.cfg;
        const stochz::Scene a = stochz::default_scene();
        stochz::Scene b = scene_file.empty() ? stochz::default_scene() : stochz::load_scene_file(scene_file);
        if (scene_file.empty()) {  // another frame of similar cost: the scene from behind, on the left
            b.name = "default, from behind";
            b.camera.view = stochz::make_look_at({-9.0, 5.0, -7.0}, {0.0, 0.8, 0.0}, {0.0, 1.0, 0.0});
            b.camera.view_close = b.camera.view;
        } else {
            b.width = 400;
            b.height = 300;
        }
        auto options = [](const stochz::Scene& s, uint64_t base) {
            stochz::PipelineOptions o;
            o.width = s.width;
            o.height = s.height;
            o.memory_base = base;
            return o;
        };

        // Alone: each pipeline on a bus and memory of its own.
        stochz::DepthPipeline a_alone("a_alone", cfg, options(a, 0));
        stochz::MemorySystem mem_a("mem_a", cfg, a_alone.memory_end());
        a_alone.memory.bind(mem_a.target);
        stochz::DepthPipeline b_alone("b_alone", cfg, options(b, 0));
        stochz::MemorySystem mem_b("mem_b", cfg, b_alone.memory_end());
        b_alone.memory.bind(mem_b.target);

        // Shared: both on one bus and memory, B's buffers after A's.
        stochz::DepthPipeline a_shared("a_shared", cfg, options(a, 0));
        stochz::DepthPipeline b_shared("b_shared", cfg, options(b, a_shared.memory_end()));
        stochz::MemorySystem shared("shared", cfg, b_shared.memory_end());
        a_shared.memory.bind(shared.target);
        b_shared.memory.bind(shared.target);

        for (stochz::DepthPipeline* p : {&a_alone, &a_shared}) p->render(a);
        for (stochz::DepthPipeline* p : {&b_alone, &b_shared}) p->render(b);
        sc_core::sc_start();

        bool ok = true;
        std::cout << "frame time alone -> shared (" << cfg.timing.mode << ")\n";
        for (auto pair : {std::make_pair(&a_alone, &a_shared), std::make_pair(&b_alone, &b_shared)}) {
            for (stochz::DepthPipeline* p : {pair.first, pair.second})
                if (!p->finished()) {
                    std::cerr << "shared_memory: " << p->stall_message() << "\n";
                    return 1;
                }
            const stochz::FrameResult& alone = pair.first->frames().at(0);
            const stochz::FrameResult& both = pair.second->frames().at(0);
            std::cout << "  " << pair.second->name() << " (" << alone.name << "): " << std::fixed << std::setprecision(3) << alone.simulated_ns / 1e3
                      << " us -> " << both.simulated_ns / 1e3 << " us (+" << std::setprecision(1)
                      << 100.0 * (both.simulated_ns / alone.simulated_ns - 1.0) << "%), " << both.hash
                      << (both.hash == alone.hash ? " (same)" : " (DIFFERENT)") << "\n";
            if (both.hash != alone.hash) {
                std::cerr << "shared_memory: a shared frame differs from the same frame rendered alone\n";
                ok = false;
            }
            if (!(both.simulated_ns > alone.simulated_ns)) {
                std::cerr << "shared_memory: sharing the bus did not lengthen the frame\n";
                ok = false;
            }
        }
        nlohmann::json bus;
        shared.report(bus);
        std::cout << "shared bus busy " << std::setprecision(3) << bus["memory.bus_busy_ns"].get<double>() / 1e3
                  << " us\n";
        return ok ? 0 : 1;
    } catch (const stochz::InputError& e) {
        std::cerr << "shared_memory: " << e.what() << "\n";
        return 2;
    }
}
