// Example 1: render a glTF (or a scene JSON) with the depth pipeline bound to
// the built-in bus and memory, in your own sc_main.
//
//   minimal_gltf FILE [--set key.path=value ...]
//
// Prints the frame's depth-buffer hash and simulated time; they equal what
// `stochz run --scene FILE` with the same --set options writes to stats.json.
#include <iostream>
#include <string>
#include <vector>

#include <stochz/stochz.h>
#include <systemc>

int sc_main(int argc, char** argv) {
    if (argc < 2) {
        std::cerr << "usage: minimal_gltf FILE [--set key.path=value ...]\n";
        return 2;
    }
    std::vector<std::string> sets;
    for (int i = 2; i + 1 < argc; i += 2)
        if (std::string(argv[i]) == "--set") sets.push_back(argv[i + 1]);
    try {
        // The configuration as the CLI layers it (defaults, then the --set overrides).
        const stochz::ResolvedConfig rc = stochz::resolve_config("", "", sets);
        const stochz::Scene scene = stochz::resolve_scene_size(stochz::load_scene_file(argv[1]), rc.cfg);

        // The platform: a pipeline, the built-in bus and memory, one binding.
        stochz::PipelineOptions opt;
        opt.width = scene.width;
        opt.height = scene.height;
        stochz::DepthPipeline gpu("gpu", rc.cfg, opt);
        stochz::MemorySystem mem("mem", rc.cfg, gpu.memory_end());
        gpu.memory.bind(mem.target);

        gpu.render(scene);
        sc_core::sc_start();

        if (!gpu.finished()) {
            std::cerr << "minimal_gltf: " << gpu.stall_message() << "\n";
            return 1;
        }
        const stochz::FrameResult& f = gpu.frames().at(0);
        std::cout << "scene " << scene.name << ": " << f.width << "x" << f.height << ", " << f.spp << " spp\n"
                  << "depth_buffer.hash " << f.hash << "\n"
                  << "frame.simulated_ns " << f.stats_flat["frame.simulated_ns"].dump() << "\n"
                  << "memory.bytes.total " << f.stats_flat["memory.bytes.total"].dump() << "\n";
        return 0;
    } catch (const stochz::InputError& e) {
        std::cerr << "minimal_gltf: " << e.what() << "\n";
        return 2;
    }
}
