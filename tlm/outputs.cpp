#include "tlm/outputs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include <stb_image_write.h>

#include "rtl_models/errors.h"
#include "rtl_models/frontend_core.h"
#include "rtl_models/sample_pattern.h"
#include "tlm/record.h"

namespace stochz {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void write_file(const fs::path& p, const void* data, size_t n) {
    std::ofstream f(p, std::ios::binary);
    f.write(static_cast<const char*>(data), std::streamsize(n));
    if (!f) throw std::runtime_error("cannot write " + p.string());
}
void write_text(const fs::path& p, const std::string& s) { write_file(p, s.data(), s.size()); }

json mat_json(const glm::dmat4& m) {
    json a = json::array();
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) a.push_back(m[c][r]);  // column-major, as glTF
    return a;
}

// Perceptual-ish false colour ramp for t in [0, 1] (dark blue -> yellow).
void ramp(double t, uint8_t* rgb) {
    t = std::clamp(t, 0.0, 1.0);
    const double stops[5][3] = {{0.05, 0.03, 0.25}, {0.35, 0.1, 0.55}, {0.8, 0.25, 0.35}, {0.98, 0.6, 0.1}, {1.0, 0.95, 0.4}};
    double s = t * 4.0;
    int i = std::min(3, int(s));
    double f = s - i;
    for (int c = 0; c < 3; ++c) rgb[c] = uint8_t(255.0 * (stops[i][c] * (1 - f) + stops[i + 1][c] * f));
}

// HiZ coarse-buffer error: per screen tile, the final coarse zmax minus the
// exact zmax of the tile's samples (in d), the largest over its sample
// groups; log-scaled false colour, black where the bound is exact. Also
// writes the figures behind it to hiz_coarse_error.json.
void write_coarse_error(const fs::path& dir, const Config& cfg, const FrameResult& r, const std::vector<uint8_t>& img) {
    const TileGeometry& g = r.tile_geometry;
    if (r.coarse.size() != size_t(g.tile_count()) || g.width != r.width) return;
    const DepthFormat f = cfg.depth.format;
    const int W = r.width, H = r.height, S = r.spp, n = g.n();
    const uint32_t clear_key = depth_key(f, clear_word(f));
    std::vector<double> err(size_t(g.screen_tiles()), 0.0);
    double max_err = 0, sum_err = 0;
    uint64_t exact_tiles = 0;
    for (int grp = 0; grp < g.groups(); ++grp)
        for (int ty = 0; ty < g.tiles_y(); ++ty)
            for (int tx = 0; tx < g.tiles_x(); ++tx) {
                uint32_t exact = 0;
                for (int y = ty * g.tile_h; y < std::min(H, (ty + 1) * g.tile_h); ++y)
                    for (int x = tx * g.tile_w; x < std::min(W, (tx + 1) * g.tile_w); ++x)
                        for (int slot = 0; slot < n; ++slot)
                            exact = std::max(exact, depth_key(f, r.depth[(size_t(y) * W + x) * S + g.member(grp, slot)]));
                const uint32_t coarse = std::min(r.coarse[size_t(g.tile_index(tx, ty, grp))].zmax_key, clear_key);
                const double e = coarse > exact
                                     ? decode_depth(f, key_to_stored(f, coarse)) - decode_depth(f, key_to_stored(f, exact))
                                     : 0.0;
                double& te = err[size_t(ty) * g.tiles_x() + tx];
                te = std::max(te, std::fabs(e));
                max_err = std::max(max_err, std::fabs(e));
                sum_err += std::fabs(e);
                exact_tiles += coarse <= exact;
            }
    std::vector<uint8_t> out(img.size());
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const size_t p = size_t(y) * W + x;
            const double e = err[size_t(y / g.tile_h) * g.tiles_x() + x / g.tile_w];
            uint8_t* o = &out[p * 3];
            if (e <= 0) {
                for (int k = 0; k < 3; ++k) o[k] = uint8_t(img[p * 3 + k] / 4);
            } else {
                // log scale from 1e-6 of depth to the frame's largest error
                const double lo = std::log10(1e-6), hi = std::log10(std::max(max_err, 2e-6));
                ramp((std::log10(std::max(e, 1e-6)) - lo) / (hi - lo), o);
            }
        }
    stbi_write_png((dir / "hiz_coarse_error.png").string().c_str(), W, H, 3, out.data(), W * 3);
    json j = {{"what", "coarse zmax minus exact zmax per tile, in d = z/w (largest over sample groups)"},
              {"scale", "log10, 1e-6 (dark) to max_error (bright); black: bound exact"},
              {"max_error", max_err},
              {"mean_error", g.tile_count() ? sum_err / g.tile_count() : 0.0},
              {"tiles", g.tile_count()},
              {"tiles_exact", exact_tiles}};
    write_text(dir / "hiz_coarse_error.json", j.dump(2) + "\n");
}

// Categorical colours of codec modes (docs/ARCHITECTURE.md, colour key):
// clear = the dimmed depth, RAW (mode 0) = red, modes 1-15 from this table.
const uint8_t kModeColours[16][3] = {
    {220, 40, 40},   {40, 90, 220},  {40, 170, 220}, {60, 200, 120}, {150, 220, 60}, {240, 210, 50},
    {240, 140, 40},  {180, 90, 220}, {230, 100, 180}, {120, 120, 255}, {0, 140, 120}, {170, 130, 60},
    {200, 200, 200}, {90, 60, 160},  {255, 180, 200}, {100, 255, 220}};

// Codec images: stored bytes per screen tile (all its sample groups) as a
// fraction of RAW on the false-colour ramp, and the mode of each tile (sample
// group 0); cleared tiles show the dimmed depth. images/codec_key.json says
// which colour is which mode and how many tiles each has.
void write_codec_images(const fs::path& dir, const FrameResult& r, const std::vector<uint8_t>& depth_img) {
    const TileGeometry& g = r.tile_geometry;
    if (r.tile_modes.size() != size_t(g.tile_count())) return;
    const int W = r.width, H = r.height, st = g.screen_tiles();
    const double raw_bytes = double(g.tile_bytes()) * g.groups();
    std::vector<uint8_t> bytes(depth_img.size()), modes(depth_img.size());
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const size_t p = size_t(y) * W + x;
            const int s = (y / g.tile_h) * g.tiles_x() + x / g.tile_w;
            uint64_t b = 0;
            for (int k = 0; k < g.groups(); ++k) b += r.tile_stored_bytes[size_t(k) * st + s];
            uint8_t* o = &bytes[p * 3];
            if (b == 0) for (int c = 0; c < 3; ++c) o[c] = uint8_t(depth_img[p * 3 + c] / 3);
            else ramp(double(b) / raw_bytes, o);
            const uint8_t m = r.tile_modes[size_t(s)];
            uint8_t* q = &modes[p * 3];
            for (int c = 0; c < 3; ++c) q[c] = m == 0xff ? uint8_t(depth_img[p * 3 + c] / 3) : kModeColours[m & 15][c];
        }
    stbi_write_png((dir / "codec_bytes.png").string().c_str(), W, H, 3, bytes.data(), W * 3);
    stbi_write_png((dir / "codec_mode.png").string().c_str(), W, H, 3, modes.data(), W * 3);
    std::vector<uint64_t> count(16, 0);
    uint64_t cleared = 0;
    for (int s = 0; s < st; ++s) {
        const uint8_t m = r.tile_modes[size_t(s)];
        if (m == 0xff) ++cleared;
        else ++count[m & 15];
    }
    json key;
    key["codec_mode.png"] = json::array();
    key["codec_mode.png"].push_back({{"mode", "clear"}, {"colour", "dimmed depth"}, {"tiles", cleared}});
    for (int m = 0; m < 16; ++m)
        if (count[size_t(m)])
            key["codec_mode.png"].push_back({{"mode", m},
                                             {"name", m < int(r.mode_names.size()) ? r.mode_names[size_t(m)] : ""},
                                             {"colour", {kModeColours[m][0], kModeColours[m][1], kModeColours[m][2]}},
                                             {"tiles", count[size_t(m)]}});
    key["codec_bytes.png"] = "stored bytes of a screen tile (all sample groups) / RAW size on the depth ramp: "
                             "dark blue 0, purple 0.25, red 0.5, orange 0.75, yellow 1 (RAW); cleared tiles show the dimmed depth";
    write_text(dir / "codec_key.json", key.dump(2) + "\n");
}

void write_images(const fs::path& dir, const Config& cfg, const FrameResult& r) {
    fs::create_directories(dir);
    const int W = r.width, H = r.height, S = r.spp;
    const DepthFormat f = cfg.depth.format;
    const uint32_t clearw = clear_word(f);
    // Depth: mean d of the pixel's samples, contrast-stretched over the written range.
    std::vector<double> d(size_t(W) * H, -1.0);
    double lo = 1.0, hi = 0.0;
    for (size_t p = 0; p < d.size(); ++p) {
        double sum = 0;
        int n = 0;
        for (int i = 0; i < S; ++i) {
            uint32_t w = r.depth[p * S + i];
            if (w == clearw) continue;
            sum += decode_depth(f, w);
            ++n;
        }
        if (n) {
            d[p] = sum / n;
            lo = std::min(lo, d[p]);
            hi = std::max(hi, d[p]);
        }
    }
    std::vector<uint8_t> img(size_t(W) * H * 3);
    for (size_t p = 0; p < d.size(); ++p) {
        uint8_t* px = &img[p * 3];
        if (d[p] < 0) { px[0] = 20; px[1] = 24; px[2] = 40; continue; }
        double t = hi > lo ? (d[p] - lo) / (hi - lo) : 0.0;
        uint8_t g = uint8_t(255.0 * (1.0 - 0.85 * t));  // near is bright
        px[0] = px[1] = px[2] = g;
    }
    stbi_write_png((dir / "depth.png").string().c_str(), W, H, 3, img.data(), W * 3);
    // HiZ culled tiles: culls per tile in false colour over the dimmed depth.
    const int tw = int(cfg.raster.tile_width), th = int(cfg.raster.tile_height);
    const int tx = (W + tw - 1) / tw;
    uint32_t maxc = 1;
    for (uint32_t c : r.hiz_culls_per_tile) maxc = std::max(maxc, c);
    std::vector<uint8_t> cul(img.size());
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            size_t p = size_t(y) * W + x;
            uint32_t c = r.hiz_culls_per_tile[size_t(y / th) * tx + x / tw];
            uint8_t* o = &cul[p * 3];
            if (c == 0) {
                for (int k = 0; k < 3; ++k) o[k] = uint8_t(img[p * 3 + k] / 3);
            } else {
                ramp(std::log1p(double(c)) / std::log1p(double(maxc)), o);
            }
        }
    stbi_write_png((dir / "hiz_culled.png").string().c_str(), W, H, 3, cul.data(), W * 3);
    write_coarse_error(dir, cfg, r, img);
    write_codec_images(dir, r, img);
}

}  // namespace

void write_outputs(const OutputOptions& o, const Scene& scene, const Config& cfg, const FrameResult& r) {
    fs::path out(o.dir);
    fs::path staging = out.parent_path() / (out.filename().string() + ".partial-" + std::to_string(::getpid()));
    fs::remove_all(staging);
    fs::create_directories(staging);
    try {
        write_text(staging / "stats.json", r.stats.dump(2) + "\n");
        write_file(staging / "depth.bin", r.depth.data(), r.depth.size() * 4);
        SamplePattern pat(r.spp, cfg.scene.seed);
        json offs = json::array();
        for (int i = 0; i < r.spp; ++i)
            offs.push_back({double(pat.sub_x(i)) / kSubpixelScale, double(pat.sub_y(i)) / kSubpixelScale});
        json dj = {{"width", r.width},
                   {"height", r.height},
                   {"spp", r.spp},
                   {"format", format_name(cfg.depth.format)},
                   {"word_bytes", 4},
                   {"byte_order", "little"},
                   {"order", "row-major pixels (row 0 at the top), then sample index"},
                   {"clear_word", clear_word(cfg.depth.format)},
                   {"sample_pattern", {{"seed", cfg.scene.seed}, {"xy_offsets_px", offs},
                                       {"subpixel_bits", kSubpixelBits}}},
                   {"hash", r.hash}};
        write_text(staging / "depth.json", dj.dump(2) + "\n");
        if (o.images) write_images(staging / "images", cfg, r);
        if (o.dump_triangles) {
            std::vector<uint32_t> words(r.triangles.size() * kTriangleRecordWords);
            for (size_t i = 0; i < r.triangles.size(); ++i) pack_triangle_record(r.triangles[i], &words[i * kTriangleRecordWords]);
            write_file(staging / "triangles.bin", words.data(), words.size() * 4);
            // The lens is fixed over the shutter; the camera pose may move.
            LensCoefficients lens = lens_coefficients(scene.camera);
            auto shutter = [&](const glm::dmat4& view, double time) {
                return json{{"view", mat_json(view)}, {"projection", mat_json(scene.camera.proj)},
                            {"coc_c0", lens.c0}, {"coc_c1", lens.c1}, {"time_s", time}};
            };
            json tj = {{"count", r.triangles.size()},
                       {"record_words", kTriangleRecordWords},
                       {"depth_format", format_name(cfg.depth.format)},
                       {"clear_value", is_complementary(cfg.depth.format) ? 0.0 : 1.0},
                       {"lens_aspect", lens.xi},
                       {"lens", {{"aperture_radius", scene.camera.lens.aperture_radius},
                                 {"focus_distance", scene.camera.lens.focus_distance},
                                 {"aspect", scene.camera.lens.aspect}}},
                       {"coc_note", "c = coc_c0 + coc_c1 * w in clip x units, signed (negative in front of the focus plane); "
                                    "a sample at lens (u, v) sees x += c u, y += c lens_aspect v"},
                       {"shutter_open", shutter(scene.camera.view, scene.shutter_open)},
                       {"shutter_close", shutter(scene.camera.moving ? scene.camera.view_close : scene.camera.view,
                                                 scene.shutter_close)}};
            write_text(staging / "triangles.json", tj.dump(2) + "\n");
        }
        if (o.dump_samples) {
            std::vector<float> s;
            s.reserve(size_t(r.width) * r.height * r.spp * 5);
            for (int y = 0; y < r.height; ++y)
                for (int x = 0; x < r.width; ++x)
                    for (int i = 0; i < r.spp; ++i) {
                        SampleTUV t = pat.tuv(x, y, i);
                        s.push_back(float(x) + float(pat.sub_x(i)) / kSubpixelScale);
                        s.push_back(float(y) + float(pat.sub_y(i)) / kSubpixelScale);
                        s.push_back(t.t);
                        s.push_back(t.u);
                        s.push_back(t.v);
                    }
            write_file(staging / "samples.bin", s.data(), s.size() * 4);
        }
        if (o.trace) write_text(staging / "trace.json", r.trace_json);
        if (r.record) {  // --record: the finished event log (tlm/record.h)
            std::error_code ec;
            fs::rename(r.record->path(), staging / "record.bin", ec);
            if (ec) {  // another file system
                fs::copy_file(r.record->path(), staging / "record.bin", fs::copy_options::overwrite_existing);
                fs::remove(r.record->path());
            }
            r.record->commit();
        }
        // Move into place: only files this run wrote are replaced.
        fs::create_directories(out);
        for (auto& e : fs::directory_iterator(staging)) {
            fs::path dst = out / e.path().filename();
            fs::remove_all(dst);
            fs::rename(e.path(), dst);
        }
        fs::remove_all(staging);
    } catch (...) {
        std::error_code ec;
        fs::remove_all(staging, ec);
        throw;
    }
}

std::string human_summary(const FrameResult& r) {
    const json& s = r.stats;
    char buf[1024];
    double mb = double(s["memory"]["bytes"]["total"].get<uint64_t>()) / 1e6;
    uint64_t tested = s["hiz"]["tiles_tested"], culled = s["hiz"]["tiles_culled"];
    std::snprintf(buf, sizeof buf,
                  "scene %s: %dx%d, %d spp, %llu triangles\n"
                  "  memory traffic %.3f MB (depth %.3f, HiZ %.3f, tile table %.3f)\n"
                  "  HiZ (%s): %llu of %llu tiles culled (%.1f%%)\n"
                  "  simulated frame %.3f us, wall %.3f s\n"
                  "  depth buffer %s %s\n",
                  s["scene"]["name"].get<std::string>().c_str(), r.width, r.height, r.spp,
                  (unsigned long long)s["scene"]["triangles"].get<uint64_t>(), mb,
                  double(s["memory"]["bytes"]["depth_read"].get<uint64_t>() + s["memory"]["bytes"]["depth_write"].get<uint64_t>()) / 1e6,
                  double(s["memory"]["bytes"]["hiz_read"].get<uint64_t>() + s["memory"]["bytes"]["hiz_write"].get<uint64_t>()) / 1e6,
                  double(s["memory"]["bytes"]["tile_table_read"].get<uint64_t>() + s["memory"]["bytes"]["tile_table_write"].get<uint64_t>()) / 1e6,
                  s["hiz"]["algorithm"].get<std::string>().c_str(), (unsigned long long)culled,
                  (unsigned long long)tested, tested ? 100.0 * double(culled) / double(tested) : 0.0,
                  s["frame"]["simulated_ns"].get<double>() / 1e3, s["frame"]["wall_s"].get<double>(),
                  s["depth_buffer"]["format"].get<std::string>().c_str(), r.hash.c_str());
    return buf;
}

}  // namespace stochz
