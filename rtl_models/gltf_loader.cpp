// glTF 2.0 loader: strict JSON/schema validation, then tinygltf for buffer
// resolution (external files, data URIs, GLB BIN chunk), then our own checks
// of every byte range and value we read. See gltf_loader.h.
#include "gltf_loader.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>

#include "rtl_models/json_util.h"
#include <tiny_gltf.h>

#include "animation.h"

namespace stochz {

using nlohmann::json;

// ============================================================================
// Shared helpers
// ============================================================================
namespace loader_detail {

std::string one_line(const std::string& s) {
    std::string out, line;
    auto flush = [&]() {
        size_t b = line.find_first_not_of(" \t"), e = line.find_last_not_of(" \t");
        if (b != std::string::npos) {
            if (!out.empty()) out += "; ";
            out += line.substr(b, e - b + 1);
        }
        line.clear();
    };
    for (char ch : s) {
        if (ch == '\n' || ch == '\r') flush();
        else line += (static_cast<unsigned char>(ch) < 0x20) ? ' ' : ch;
    }
    flush();
    return out;
}

std::string read_file(const std::string& path, size_t max_bytes) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0)
        throw input_error(path, "", std::string("cannot open file: ") + std::strerror(errno));
    if (!S_ISREG(st.st_mode)) throw input_error(path, "", "not a regular file");
    if (uint64_t(st.st_size) > max_bytes)
        throw input_error(path, "", "file too large (" + std::to_string(st.st_size) + " bytes, limit " +
                                        std::to_string(max_bytes) + ")");
    std::ifstream f(path, std::ios::binary);
    if (!f) throw input_error(path, "", std::string("cannot open file: ") + std::strerror(errno));
    std::string data(size_t(st.st_size), '\0');
    if (!data.empty() && !f.read(&data[0], std::streamsize(data.size())))
        throw input_error(path, "", "read error");
    return data;
}

nlohmann::json parse_json_strict(const std::string& text, const std::string& file) {
    constexpr int kMaxDepth = 64;
    std::vector<std::unordered_set<std::string>> keys;
    std::string problem;
    auto cb = [&](int depth, json::parse_event_t ev, json& parsed) -> bool {
        if (!problem.empty()) return false;
        switch (ev) {
            case json::parse_event_t::object_start:
            case json::parse_event_t::array_start:
                if (depth >= kMaxDepth) {
                    problem = "JSON nesting deeper than " + std::to_string(kMaxDepth) + " levels";
                    throw input_error(file, "", problem);
                }
                if (ev == json::parse_event_t::object_start) keys.emplace_back();
                break;
            case json::parse_event_t::object_end:
                if (!keys.empty()) keys.pop_back();
                break;
            case json::parse_event_t::key:
                if (!keys.empty() && parsed.is_string() &&
                    !keys.back().insert(parsed.get_ref<const std::string&>()).second) {
                    problem = "duplicate JSON key \"" + parsed.get<std::string>() + "\"";
                    throw input_error(file, "", problem);
                }
                break;
            default:
                break;
        }
        return true;
    };
    auto strip = [](std::string w) {
        const auto pos = w.find("] ");
        if (w.compare(0, 16, "[json.exception.") == 0 && pos != std::string::npos) w = w.substr(pos + 2);
        return one_line(w);
    };
    try {
        return json::parse(text, cb, /*allow_exceptions=*/true, /*ignore_comments=*/false);
    } catch (const json::parse_error& e) {
        throw input_error(file, "", "JSON syntax error: " + strip(e.what()));
    } catch (const InputError&) {
        throw;
    } catch (const json::exception& e) {
        throw input_error(file, "", "JSON error: " + strip(e.what()));
    }
}

std::string file_stem(const std::string& path) {
    size_t s = path.find_last_of('/');
    std::string base = (s == std::string::npos) ? path : path.substr(s + 1);
    size_t d = base.find_last_of('.');
    if (d != std::string::npos && d > 0) base = base.substr(0, d);
    return base;
}

std::string dir_name(const std::string& path) {
    size_t s = path.find_last_of('/');
    if (s == std::string::npos) return "";
    if (s == 0) return "/";
    return path.substr(0, s);
}

std::string join_path(const std::string& dir, const std::string& rel) {
    if (rel.empty() || rel[0] == '/' || dir.empty()) return rel;
    if (dir.back() == '/') return dir + rel;
    return dir + "/" + rel;
}

std::string lower_ext(const std::string& path) {
    size_t s = path.find_last_of('/');
    size_t d = path.find_last_of('.');
    if (d == std::string::npos || (s != std::string::npos && d < s)) return "";
    std::string e = path.substr(d);
    for (auto& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

}  // namespace loader_detail

using namespace loader_detail;

namespace {

// ============================================================================
// JSON schema checks for the glTF 2.0 core (types, required fields, enums,
// numeric ranges, index references). Unknown properties are allowed (the
// glTF schema allows them); "extensions" must be an object of objects.
// ============================================================================
class SchemaCheck {
public:
    SchemaCheck(const std::string& file, const json& root) : file_(file), root_(root) {}

    [[noreturn]] void fail(const std::string& field, const std::string& what) const {
        throw input_error(file_, field, what);
    }

    static std::string at(const std::string& p, const char* k) { return p.empty() ? k : p + "." + k; }
    static std::string idx(const std::string& p, size_t i) { return p + "[" + std::to_string(i) + "]"; }

    size_t count(const char* arr) const {
        auto it = root_.find(arr);
        return (it != root_.end() && it->is_array()) ? it->size() : 0;
    }


    const json* get(const json& o, const std::string& p, const char* k, bool required) const {
        auto it = o.find(k);
        if (it == o.end()) {
            if (required) fail(at(p, k), "required property missing");
            return nullptr;
        }
        return &*it;
    }

    void expect_object(const json& j, const std::string& p) const {
        if (!j.is_object()) fail(p, std::string("must be an object, got ") + json_type_name(j));
    }

    // Non-negative integer <= INT32_MAX (tinygltf stores many of these as int).
    uint64_t uint_value(const json& j, const std::string& p, uint64_t lo = 0,
                        uint64_t hi = uint64_t(std::numeric_limits<int32_t>::max())) const {
        if (!j.is_number_integer()) fail(p, std::string("must be an integer, got ") + json_type_name(j));
        if (!j.is_number_unsigned() && j.get<int64_t>() < 0)
            fail(p, "must be >= " + std::to_string(lo) + ", got " + std::to_string(j.get<int64_t>()));
        const uint64_t v = j.get<uint64_t>();
        if (v < lo || v > hi)
            fail(p, "value " + std::to_string(v) + " out of range [" + std::to_string(lo) + ", " +
                        std::to_string(hi) + "]");
        return v;
    }

    const json* uint_field(const json& o, const std::string& p, const char* k, bool required,
                           uint64_t lo = 0,
                           uint64_t hi = uint64_t(std::numeric_limits<int32_t>::max())) const {
        const json* j = get(o, p, k, required);
        if (j) uint_value(*j, at(p, k), lo, hi);
        return j;
    }

    void id_value(const json& j, const std::string& p, const char* arr) const {
        if (!j.is_number_integer()) fail(p, std::string("must be an integer index, got ") + json_type_name(j));
        if (!j.is_number_unsigned() && j.get<int64_t>() < 0)
            fail(p, "index " + std::to_string(j.get<int64_t>()) + " is negative");
        const uint64_t v = j.get<uint64_t>();
        const size_t n = count(arr);
        if (v >= n)
            fail(p, "index " + std::to_string(v) + " out of range (" + std::to_string(n) + " " + arr + ")");
    }

    void id_field(const json& o, const std::string& p, const char* k, const char* arr, bool required) const {
        if (const json* j = get(o, p, k, required)) id_value(*j, at(p, k), arr);
    }

    void id_array(const json& o, const std::string& p, const char* k, const char* arr, bool required,
                  bool nonempty, bool unique) const {
        const json* j = get(o, p, k, required);
        if (!j) return;
        const std::string q = at(p, k);
        if (!j->is_array()) fail(q, std::string("must be an array, got ") + json_type_name(*j));
        if (nonempty && j->empty()) fail(q, "must not be empty");
        std::set<uint64_t> seen;
        for (size_t i = 0; i < j->size(); ++i) {
            id_value((*j)[i], idx(q, i), arr);
            if (unique && !seen.insert((*j)[i].get<uint64_t>()).second)
                fail(idx(q, i), "duplicate index " + std::to_string((*j)[i].get<uint64_t>()));
        }
    }

    // Finite number; range (lo, hi) with exclusive/inclusive bounds.
    double num_value(const json& j, const std::string& p, double lo = -HUGE_VAL, bool lo_excl = false,
                     double hi = HUGE_VAL, bool hi_excl = false) const {
        if (!j.is_number()) fail(p, std::string("must be a number, got ") + json_type_name(j));
        const double v = j.get<double>();
        if (!std::isfinite(v)) fail(p, "must be finite");
        if ((lo_excl ? v <= lo : v < lo) || (hi_excl ? v >= hi : v > hi)) {
            std::ostringstream os;
            os << "value " << v << " out of range " << (lo_excl ? "(" : "[") << lo << ", " << hi
               << (hi_excl ? ")" : "]");
            fail(p, os.str());
        }
        return v;
    }

    const json* num_field(const json& o, const std::string& p, const char* k, bool required,
                          double lo = -HUGE_VAL, bool lo_excl = false, double hi = HUGE_VAL,
                          bool hi_excl = false) const {
        const json* j = get(o, p, k, required);
        if (j) num_value(*j, at(p, k), lo, lo_excl, hi, hi_excl);
        return j;
    }

    void num_array(const json& o, const std::string& p, const char* k, size_t nmin, size_t nmax,
                   bool required = false) const {
        const json* j = get(o, p, k, required);
        if (!j) return;
        const std::string q = at(p, k);
        if (!j->is_array()) fail(q, std::string("must be an array, got ") + json_type_name(*j));
        if (j->size() < nmin || j->size() > nmax) {
            fail(q, nmin == nmax ? "must have " + std::to_string(nmin) + " elements, got " + std::to_string(j->size())
                                 : "must have " + std::to_string(nmin) + ".." + std::to_string(nmax) +
                                       " elements, got " + std::to_string(j->size()));
        }
        for (size_t i = 0; i < j->size(); ++i) num_value((*j)[i], idx(q, i));
    }

    const json* str_field(const json& o, const std::string& p, const char* k, bool required) const {
        const json* j = get(o, p, k, required);
        if (j && !j->is_string()) fail(at(p, k), std::string("must be a string, got ") + json_type_name(*j));
        return j;
    }

    void str_array(const json& o, const std::string& p, const char* k) const {
        const json* j = get(o, p, k, false);
        if (!j) return;
        const std::string q = at(p, k);
        if (!j->is_array()) fail(q, std::string("must be an array, got ") + json_type_name(*j));
        for (size_t i = 0; i < j->size(); ++i)
            if (!(*j)[i].is_string()) fail(idx(q, i), std::string("must be a string, got ") + json_type_name((*j)[i]));
    }

    void bool_field(const json& o, const std::string& p, const char* k) const {
        const json* j = get(o, p, k, false);
        if (j && !j->is_boolean()) fail(at(p, k), std::string("must be a boolean, got ") + json_type_name(*j));
    }

    void enum_int(const json& o, const std::string& p, const char* k, std::initializer_list<int> allowed,
                  bool required) const {
        const json* j = get(o, p, k, required);
        if (!j) return;
        const std::string q = at(p, k);
        if (!j->is_number_integer()) fail(q, std::string("must be an integer, got ") + json_type_name(*j));
        const int64_t v = j->is_number_unsigned() && j->get<uint64_t>() > uint64_t(INT64_MAX)
                              ? INT64_MAX
                              : j->get<int64_t>();
        for (int a : allowed)
            if (v == a) return;
        fail(q, "invalid value " + j->dump());
    }

    void enum_str(const json& o, const std::string& p, const char* k, std::initializer_list<const char*> allowed,
                  bool required) const {
        const json* j = str_field(o, p, k, required);
        if (!j) return;
        std::string list;
        for (const char* a : allowed) {
            if (j->get_ref<const std::string&>() == a) return;
            list += std::string(list.empty() ? "" : ", ") + a;
        }
        fail(at(p, k), "invalid value " + j->dump() + " (expected " + list + ")");
    }

    // name / extensions / extras, common to every glTF property.
    void common(const json& o, const std::string& p) const {
        str_field(o, p, "name", false);
        if (const json* e = get(o, p, "extensions", false)) {
            const std::string q = at(p, "extensions");
            expect_object(*e, q);
            for (auto it = e->begin(); it != e->end(); ++it)
                if (!it->is_object()) fail(q + "." + it.key(), std::string("must be an object, got ") + json_type_name(*it));
        }
    }

    template <class F>
    void each(const json& o, const std::string& p, const char* k, bool required, bool nonempty, F fn) const {
        const json* j = get(o, p, k, required);
        if (!j) return;
        const std::string q = at(p, k);
        if (!j->is_array()) fail(q, std::string("must be an array, got ") + json_type_name(*j));
        if (nonempty && j->empty()) fail(q, "must not be empty");
        for (size_t i = 0; i < j->size(); ++i) {
            const std::string e = idx(q, i);
            expect_object((*j)[i], e);
            common((*j)[i], e);
            fn((*j)[i], e, i);
        }
    }

    void texture_info(const json& o, const std::string& p, const char* k, const char* extra_num) const {
        const json* t = get(o, p, k, false);
        if (!t) return;
        const std::string q = at(p, k);
        expect_object(*t, q);
        common(*t, q);
        id_field(*t, q, "index", "textures", true);
        uint_field(*t, q, "texCoord", false);
        if (extra_num) num_field(*t, q, extra_num, false);
    }

    void attributes(const json& o, const std::string& p, const char* k, bool required) const {
        const json* a = get(o, p, k, required);
        if (!a) return;
        const std::string q = at(p, k);
        expect_object(*a, q);
        for (auto it = a->begin(); it != a->end(); ++it) id_value(*it, q + "." + it.key(), "accessors");
    }

    void run(bool is_glb, size_t bin_chunk_size, bool has_bin_chunk) const {
        const json& r = root_;
        expect_object(r, "");
        common(r, "");
        str_array(r, "", "extensionsUsed");
        str_array(r, "", "extensionsRequired");
        {
            const json* a = get(r, "", "asset", true);
            expect_object(*a, "asset");
            common(*a, "asset");
            str_field(*a, "asset", "version", true);
            str_field(*a, "asset", "minVersion", false);
            str_field(*a, "asset", "generator", false);
            str_field(*a, "asset", "copyright", false);
            const std::string& v = (*a)["version"].get_ref<const std::string&>();
            if (v.compare(0, 2, "2.") != 0) fail("asset.version", "glTF version \"" + v + "\" not supported (need 2.x)");
        }
        id_field(r, "", "scene", "scenes", false);
        each(r, "", "scenes", false, false, [&](const json& s, const std::string& p, size_t) {
            id_array(s, p, "nodes", "nodes", false, false, true);
        });
        each(r, "", "nodes", false, false, [&](const json& n, const std::string& p, size_t) {
            id_field(n, p, "camera", "cameras", false);
            id_field(n, p, "mesh", "meshes", false);
            id_field(n, p, "skin", "skins", false);
            id_array(n, p, "children", "nodes", false, true, true);
            num_array(n, p, "matrix", 16, 16);
            num_array(n, p, "rotation", 4, 4);
            num_array(n, p, "scale", 3, 3);
            num_array(n, p, "translation", 3, 3);
            num_array(n, p, "weights", 1, 1u << 20);
            if (n.contains("matrix") && (n.contains("rotation") || n.contains("scale") || n.contains("translation")))
                fail(p + ".matrix", "a node must not have both matrix and translation/rotation/scale");
        });
        each(r, "", "meshes", false, false, [&](const json& m, const std::string& p, size_t) {
            num_array(m, p, "weights", 1, 1u << 20);
            each(m, p, "primitives", true, true, [&](const json& pr, const std::string& q, size_t) {
                attributes(pr, q, "attributes", true);
                id_field(pr, q, "indices", "accessors", false);
                id_field(pr, q, "material", "materials", false);
                enum_int(pr, q, "mode", {0, 1, 2, 3, 4, 5, 6}, false);
                if (const json* t = get(pr, q, "targets", false)) {
                    const std::string tq = at(q, "targets");
                    if (!t->is_array()) fail(tq, std::string("must be an array, got ") + json_type_name(*t));
                    for (size_t i = 0; i < t->size(); ++i) {
                        expect_object((*t)[i], idx(tq, i));
                        for (auto it = (*t)[i].begin(); it != (*t)[i].end(); ++it)
                            id_value(*it, idx(tq, i) + "." + it.key(), "accessors");
                    }
                }
                if (const json* e = get(pr, q, "extensions", false)) {
                    for (const char* bad : {"KHR_draco_mesh_compression", "EXT_meshopt_compression"})
                        if (e->contains(bad)) fail(at(q, "extensions") + "." + bad, "not supported");
                }
            });
        });
        each(r, "", "accessors", false, false, [&](const json& a, const std::string& p, size_t) {
            id_field(a, p, "bufferView", "bufferViews", false);
            uint_field(a, p, "byteOffset", false);
            enum_int(a, p, "componentType", {5120, 5121, 5122, 5123, 5125, 5126}, true);
            bool_field(a, p, "normalized");
            uint_field(a, p, "count", true, 1);
            enum_str(a, p, "type", {"SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"}, true);
            num_array(a, p, "max", 1, 16);
            num_array(a, p, "min", 1, 16);
            if (const json* s = get(a, p, "sparse", false)) {
                const std::string q = at(p, "sparse");
                expect_object(*s, q);
                common(*s, q);
                uint_field(*s, q, "count", true, 1);
                const json* ind = get(*s, q, "indices", true);
                const std::string qi = at(q, "indices");
                expect_object(*ind, qi);
                common(*ind, qi);
                id_field(*ind, qi, "bufferView", "bufferViews", true);
                uint_field(*ind, qi, "byteOffset", false);
                enum_int(*ind, qi, "componentType", {5121, 5123, 5125}, true);
                const json* val = get(*s, q, "values", true);
                const std::string qv = at(q, "values");
                expect_object(*val, qv);
                common(*val, qv);
                id_field(*val, qv, "bufferView", "bufferViews", true);
                uint_field(*val, qv, "byteOffset", false);
            }
        });
        each(r, "", "bufferViews", false, false, [&](const json& b, const std::string& p, size_t) {
            id_field(b, p, "buffer", "buffers", true);
            uint_field(b, p, "byteOffset", false);
            uint_field(b, p, "byteLength", true, 1);
            uint_field(b, p, "byteStride", false, 4, 252);
            enum_int(b, p, "target", {34962, 34963}, false);
        });
        each(r, "", "buffers", false, false, [&](const json& b, const std::string& p, size_t i) {
            const json* len = uint_field(b, p, "byteLength", true, 1);
            const json* uri = str_field(b, p, "uri", false);
            if (!uri) {
                if (!is_glb || i != 0)
                    fail(at(p, "uri"), is_glb ? "required (only buffers[0] may refer to the GLB BIN chunk)"
                                              : "required property missing");
                if (!has_bin_chunk) fail(p, "refers to the GLB BIN chunk but the file has none");
                if (len->get<uint64_t>() > bin_chunk_size)
                    fail(at(p, "byteLength"), std::to_string(len->get<uint64_t>()) + " > GLB BIN chunk size " +
                                                  std::to_string(bin_chunk_size));
            } else if (uri->get_ref<const std::string&>().empty()) {
                fail(at(p, "uri"), "must not be empty");
            }
        });
        each(r, "", "cameras", false, false, [&](const json& c, const std::string& p, size_t) {
            enum_str(c, p, "type", {"perspective", "orthographic"}, true);
            const std::string& t = c["type"].get_ref<const std::string&>();
            const json* per = get(c, p, "perspective", t == "perspective");
            if (per) {
                const std::string q = at(p, "perspective");
                expect_object(*per, q);
                common(*per, q);
                num_field(*per, q, "aspectRatio", false, 0.0, true);
                num_field(*per, q, "yfov", true, 0.0, true, 3.141592653589793, true);
                num_field(*per, q, "znear", true, 0.0, true);
                num_field(*per, q, "zfar", false, 0.0, true);
            }
            const json* ort = get(c, p, "orthographic", t == "orthographic");
            if (ort) {
                const std::string q = at(p, "orthographic");
                expect_object(*ort, q);
                common(*ort, q);
                num_field(*ort, q, "xmag", true);
                num_field(*ort, q, "ymag", true);
                num_field(*ort, q, "znear", true, 0.0);
                num_field(*ort, q, "zfar", true, 0.0, true);
            }
        });
        each(r, "", "materials", false, false, [&](const json& m, const std::string& p, size_t) {
            if (const json* pbr = get(m, p, "pbrMetallicRoughness", false)) {
                const std::string q = at(p, "pbrMetallicRoughness");
                expect_object(*pbr, q);
                common(*pbr, q);
                num_array(*pbr, q, "baseColorFactor", 4, 4);
                texture_info(*pbr, q, "baseColorTexture", nullptr);
                num_field(*pbr, q, "metallicFactor", false, 0.0, false, 1.0);
                num_field(*pbr, q, "roughnessFactor", false, 0.0, false, 1.0);
                texture_info(*pbr, q, "metallicRoughnessTexture", nullptr);
            }
            texture_info(m, p, "normalTexture", "scale");
            texture_info(m, p, "occlusionTexture", "strength");
            texture_info(m, p, "emissiveTexture", nullptr);
            num_array(m, p, "emissiveFactor", 3, 3);
            enum_str(m, p, "alphaMode", {"OPAQUE", "MASK", "BLEND"}, false);
            num_field(m, p, "alphaCutoff", false, 0.0);
            bool_field(m, p, "doubleSided");
        });
        each(r, "", "textures", false, false, [&](const json& t, const std::string& p, size_t) {
            id_field(t, p, "sampler", "samplers", false);
            id_field(t, p, "source", "images", false);
        });
        each(r, "", "images", false, false, [&](const json& im, const std::string& p, size_t) {
            str_field(im, p, "uri", false);
            str_field(im, p, "mimeType", false);
            id_field(im, p, "bufferView", "bufferViews", false);
        });
        each(r, "", "samplers", false, false, [&](const json& s, const std::string& p, size_t) {
            enum_int(s, p, "magFilter", {9728, 9729}, false);
            enum_int(s, p, "minFilter", {9728, 9729, 9984, 9985, 9986, 9987}, false);
            enum_int(s, p, "wrapS", {33071, 33648, 10497}, false);
            enum_int(s, p, "wrapT", {33071, 33648, 10497}, false);
        });
        each(r, "", "skins", false, false, [&](const json& s, const std::string& p, size_t) {
            id_field(s, p, "inverseBindMatrices", "accessors", false);
            id_field(s, p, "skeleton", "nodes", false);
            id_array(s, p, "joints", "nodes", true, true, true);
        });
        each(r, "", "animations", false, false, [&](const json& a, const std::string& p, size_t) {
            const json* samplers = get(a, p, "samplers", true);
            const size_t ns = samplers->is_array() ? samplers->size() : 0;
            each(a, p, "samplers", true, true, [&](const json& s, const std::string& q, size_t) {
                id_field(s, q, "input", "accessors", true);
                id_field(s, q, "output", "accessors", true);
                enum_str(s, q, "interpolation", {"LINEAR", "STEP", "CUBICSPLINE"}, false);
            });
            each(a, p, "channels", true, true, [&](const json& c, const std::string& q, size_t) {
                const json* sm = uint_field(c, q, "sampler", true);
                if (sm->get<uint64_t>() >= ns)
                    fail(at(q, "sampler"), "index " + std::to_string(sm->get<uint64_t>()) + " out of range (" +
                                               std::to_string(ns) + " samplers)");
                const json* t = get(c, q, "target", true);
                const std::string tq = at(q, "target");
                expect_object(*t, tq);
                common(*t, tq);
                id_field(*t, tq, "node", "nodes", false);
                enum_str(*t, tq, "path", {"translation", "rotation", "scale", "weights", "pointer"}, true);
            });
        });
        if (const json* req = get(r, "", "extensionsRequired", false)) {
            for (size_t i = 0; i < req->size(); ++i) {
                const std::string& e = (*req)[i].get_ref<const std::string&>();
                if (e == "KHR_draco_mesh_compression" || e == "EXT_meshopt_compression" ||
                    e == "KHR_meshopt_compression" || e == "EXT_mesh_gpu_instancing")
                    fail(idx("extensionsRequired", i), "extension " + e + " not supported");
            }
        }
    }

private:
    const std::string& file_;
    const json& root_;
};

// ============================================================================
// GLB container
// ============================================================================
struct GlbInfo {
    std::string json_text;
    bool has_bin = false;
    size_t bin_size = 0;
    size_t total_length = 0;
};

uint32_t rd_u32(const std::string& d, size_t off) {
    uint32_t v;
    std::memcpy(&v, d.data() + off, 4);
    return v;  // little-endian host assumed (x86/ARM)
}

GlbInfo parse_glb(const std::string& d, const std::string& file) {
    GlbInfo g;
    if (d.size() < 12) throw input_error(file, "GLB header", "truncated (" + std::to_string(d.size()) + " bytes)");
    const uint32_t version = rd_u32(d, 4), length = rd_u32(d, 8);
    if (version != 2) throw input_error(file, "GLB header", "version " + std::to_string(version) + " not supported");
    if (length > d.size())
        throw input_error(file, "GLB header", "truncated: header says " + std::to_string(length) +
                                                  " bytes, file has " + std::to_string(d.size()));
    if (length < 20) throw input_error(file, "GLB header", "length " + std::to_string(length) + " too small");
    g.total_length = length;
    const uint32_t jlen = rd_u32(d, 12), jtype = rd_u32(d, 16);
    if (jtype != 0x4E4F534Au) throw input_error(file, "GLB chunk 0", "first chunk is not JSON");
    if (uint64_t(jlen) + 20 > length)
        throw input_error(file, "GLB chunk 0", "truncated: chunk length " + std::to_string(jlen) + " exceeds file");
    g.json_text = d.substr(20, jlen);
    size_t off = 20 + size_t(jlen);
    while (off < length) {
        if (length - off < 8) throw input_error(file, "GLB chunk header", "truncated at byte " + std::to_string(off));
        const uint32_t clen = rd_u32(d, off), ctype = rd_u32(d, off + 4);
        if (uint64_t(off) + 8 + clen > length)
            throw input_error(file, "GLB chunk at byte " + std::to_string(off),
                              "truncated: chunk length " + std::to_string(clen) + " exceeds file");
        if (ctype == 0x004E4942u) {
            if (g.has_bin) throw input_error(file, "GLB chunk at byte " + std::to_string(off), "second BIN chunk");
            g.has_bin = true;
            g.bin_size = clen;
        }
        off += 8 + size_t(clen);
    }
    return g;
}

// ============================================================================
// tinygltf glue: our own file system callbacks (no wordexp path expansion,
// size limit) and no image decoding (depth only needs geometry).
// ============================================================================
constexpr size_t kMaxFileBytes = size_t(1) << 30;
constexpr uint64_t kMaxAccessorCount = uint64_t(1) << 26;
constexpr uint64_t kMaxZeroAccessorCount = uint64_t(1) << 22;

bool fs_exists(const std::string& path, void*) {
    struct stat st {};
    return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}
std::string fs_expand(const std::string& path, void*) { return path; }
bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void*) {
    try {
        std::string d = read_file(path, kMaxFileBytes);
        out->assign(d.begin(), d.end());
        return true;
    } catch (const InputError& e) {
        if (err) *err += std::string(e.what()) + "\n";
        return false;
    }
}
bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err += "writing is disabled\n";
    return false;
}
bool no_image_load(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                   void*) {
    return true;
}

// ============================================================================
// Accessor reading with byte-range validation
// ============================================================================
int component_size(int ct) {
    switch (ct) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
        default: return 0;
    }
}

const char* component_name(int ct) {
    switch (ct) {
        case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
        case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
        default: return "?";
    }
}

const char* type_str(int t) {
    switch (t) {
        case TINYGLTF_TYPE_SCALAR: return "SCALAR";
        case TINYGLTF_TYPE_VEC2: return "VEC2";
        case TINYGLTF_TYPE_VEC3: return "VEC3";
        case TINYGLTF_TYPE_VEC4: return "VEC4";
        case TINYGLTF_TYPE_MAT2: return "MAT2";
        case TINYGLTF_TYPE_MAT3: return "MAT3";
        case TINYGLTF_TYPE_MAT4: return "MAT4";
        default: return "?";
    }
}

double decode_component(const unsigned char* p, int ct, bool normalized) {
    switch (ct) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float f;
            std::memcpy(&f, p, 4);
            return double(f);
        }
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            const double v = double(int8_t(p[0]));
            return normalized ? std::max(v / 127.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
            const double v = double(p[0]);
            return normalized ? v / 255.0 : v;
        }
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            int16_t s;
            std::memcpy(&s, p, 2);
            return normalized ? std::max(double(s) / 32767.0, -1.0) : double(s);
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t s;
            std::memcpy(&s, p, 2);
            return normalized ? double(s) / 65535.0 : double(s);
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            uint32_t u;
            std::memcpy(&u, p, 4);
            return normalized ? double(u) / 4294967295.0 : double(u);
        }
        default: return 0.0;
    }
}

uint32_t decode_index(const unsigned char* p, int ct) {
    switch (ct) {
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return p[0];
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t s;
            std::memcpy(&s, p, 2);
            return s;
        }
        default: {
            uint32_t u;
            std::memcpy(&u, p, 4);
            return u;
        }
    }
}

class GltfReader {
public:
    GltfReader(const std::string& file, const tinygltf::Model& m, const json& j)
        : file_(file), m_(m), j_(j) {}

    [[noreturn]] void fail(const std::string& field, const std::string& what) const {
        throw input_error(file_, field, what);
    }

    void check_buffers_and_views() const {
        for (size_t i = 0; i < m_.buffers.size(); ++i) {
            const uint64_t declared = j_["buffers"][i]["byteLength"].get<uint64_t>();
            if (m_.buffers[i].data.size() < declared)
                fail("buffers[" + std::to_string(i) + "]", "data has " + std::to_string(m_.buffers[i].data.size()) +
                                                               " bytes, byteLength says " + std::to_string(declared));
        }
        for (size_t i = 0; i < m_.bufferViews.size(); ++i) {
            const auto& bv = m_.bufferViews[i];
            const uint64_t size = m_.buffers[size_t(bv.buffer)].data.size();
            if (uint64_t(bv.byteOffset) + uint64_t(bv.byteLength) > size)
                fail("bufferViews[" + std::to_string(i) + "]",
                     "byte range [" + std::to_string(bv.byteOffset) + ", " +
                         std::to_string(uint64_t(bv.byteOffset) + bv.byteLength) + ") exceeds buffers[" +
                         std::to_string(bv.buffer) + "] size " + std::to_string(size));
        }
    }

    // Element decoder over a validated byte range. elem(i) points at element i.
    struct View {
        const unsigned char* base = nullptr;
        size_t stride = 0;
    };

    View view_for(int bv_index, uint64_t offset, uint64_t count, uint64_t elem_size, bool honour_stride,
                  const std::string& who, const std::string& bv_field) const {
        const auto& bv = m_.bufferViews[size_t(bv_index)];
        uint64_t stride = elem_size;
        if (honour_stride && bv.byteStride != 0) {
            stride = bv.byteStride;
            if (stride < elem_size)
                fail(bv_field + ".byteStride", std::to_string(stride) + " < element size " +
                                                   std::to_string(elem_size) + " of " + who);
        }
        const uint64_t end = offset + stride * (count - 1) + elem_size;
        if (end > bv.byteLength)
            fail(who, "byte range [" + std::to_string(offset) + ", " + std::to_string(end) + ") exceeds " +
                          bv_field + ".byteLength " + std::to_string(bv.byteLength));
        View v;
        v.base = m_.buffers[size_t(bv.buffer)].data.data() + bv.byteOffset + offset;
        v.stride = size_t(stride);
        return v;
    }

    // Generic accessor read: calls put(i, element pointer) for base data and
    // sparse substitutions (in that order). zero(i) where no bufferView.
    // Generic accessor read. All byte ranges are validated first, then
    // init(count) allocates, then put(i, element pointer) is called for the
    // base data and the sparse substitutions (in that order); zero(i) where
    // the accessor has no bufferView.
    template <class Init, class Put, class Zero>
    void read_accessor(int ai, uint64_t elem_size, Init init, Put put, Zero zero) const {
        const auto& a = m_.accessors[size_t(ai)];
        const std::string who = "accessors[" + std::to_string(ai) + "]";
        const uint64_t count = a.count;
        if (count > kMaxAccessorCount)
            fail(who + ".count", std::to_string(count) + " exceeds the limit " + std::to_string(kMaxAccessorCount));
        View v;
        if (a.bufferView >= 0)
            v = view_for(a.bufferView, a.byteOffset, count, elem_size, true, who,
                         "bufferViews[" + std::to_string(a.bufferView) + "]");
        else if (count > kMaxZeroAccessorCount)
            fail(who + ".count", std::to_string(count) + " exceeds the limit " +
                                     std::to_string(kMaxZeroAccessorCount) + " for accessors without bufferView");
        View iv, vv;
        uint64_t n = 0;
        int ict = 0, isz = 0;
        const std::string sw = who + ".sparse";
        if (a.sparse.isSparse) {
            n = uint64_t(a.sparse.count);
            if (n > count) fail(sw + ".count", std::to_string(n) + " > accessor count " + std::to_string(count));
            ict = a.sparse.indices.componentType;
            isz = component_size(ict);
            iv = view_for(a.sparse.indices.bufferView, uint64_t(a.sparse.indices.byteOffset), n, uint64_t(isz), false,
                          sw + ".indices", "bufferViews[" + std::to_string(a.sparse.indices.bufferView) + "]");
            vv = view_for(a.sparse.values.bufferView, uint64_t(a.sparse.values.byteOffset), n, elem_size, false,
                          sw + ".values", "bufferViews[" + std::to_string(a.sparse.values.bufferView) + "]");
        }
        init(size_t(count));
        if (a.bufferView >= 0) {
            for (size_t i = 0; i < count; ++i) put(i, v.base + i * v.stride);
        } else {
            for (size_t i = 0; i < count; ++i) zero(i);
        }
        int64_t prev = -1;
        for (size_t k = 0; k < n; ++k) {
            const uint32_t t = decode_index(iv.base + k * size_t(isz), ict);
            if (t >= count)
                fail(sw + ".indices", "element " + std::to_string(k) + ": index " + std::to_string(t) +
                                          " >= accessor count " + std::to_string(count));
            if (int64_t(t) <= prev)
                fail(sw + ".indices", "element " + std::to_string(k) + ": indices must be strictly increasing");
            prev = t;
            put(t, vv.base + k * vv.stride);
        }
    }

    std::vector<glm::dvec3> read_positions(int ai, const std::string& field) const {
        const auto& a = m_.accessors[size_t(ai)];
        const std::string who = "accessors[" + std::to_string(ai) + "]";
        if (a.type != TINYGLTF_TYPE_VEC3)
            fail(field, who + " has type " + type_str(a.type) + ", POSITION needs VEC3");
        const int ct = a.componentType;
        if (ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            fail(field, who + ": componentType UNSIGNED_INT not supported for POSITION");
        if (ct == TINYGLTF_COMPONENT_TYPE_FLOAT && a.normalized)
            fail(field, who + ": FLOAT accessors must not be normalized");
        const int cs = component_size(ct);
        std::vector<glm::dvec3> pos;
        const bool norm = a.normalized;
        read_accessor(
            ai, uint64_t(cs) * 3, [&](size_t n) { pos.resize(n); },
            [&](size_t i, const unsigned char* p) {
                pos[i] = glm::dvec3(decode_component(p, ct, norm), decode_component(p + cs, ct, norm),
                                    decode_component(p + 2 * cs, ct, norm));
            },
            [&](size_t i) { pos[i] = glm::dvec3(0.0); });
        for (size_t i = 0; i < pos.size(); ++i) {
            const auto& p = pos[i];
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
                std::ostringstream os;
                os << who << " element " << i << " is not finite (" << p.x << ", " << p.y << ", " << p.z << ")";
                fail(field, os.str());
            }
        }
        return pos;
    }

    // Numeric accessor of `type` into doubles (count * components, element
    // major). `cts` lists the allowed component types; integer types must be
    // normalized when `ints_normalized`, and must not be otherwise. Values
    // must be finite.
    std::vector<double> read_numbers(int ai, const std::string& field, int type, std::initializer_list<int> cts,
                                     bool ints_normalized, const char* what) const {
        const auto& a = m_.accessors[size_t(ai)];
        const std::string who = "accessors[" + std::to_string(ai) + "]";
        if (a.type != type)
            fail(field, who + " has type " + type_str(a.type) + ", " + what + " needs " + type_str(type));
        const int ct = a.componentType;
        bool ok = false;
        std::string list;
        for (int c : cts) {
            ok = ok || c == ct;
            list += std::string(list.empty() ? "" : "/") + component_name(c);
        }
        if (!ok)
            fail(field, who + ": componentType " + component_name(ct) + " not allowed for " + what + " (need " + list +
                            ")");
        if (ct == TINYGLTF_COMPONENT_TYPE_FLOAT && a.normalized)
            fail(field, who + ": FLOAT accessors must not be normalized");
        if (ct != TINYGLTF_COMPONENT_TYPE_FLOAT && a.normalized != ints_normalized)
            fail(field, who + (ints_normalized ? ": integer " + std::string(what) + " must be normalized"
                                               : ": " + std::string(what) + " must not be normalized"));
        const int nc = (type == TINYGLTF_TYPE_SCALAR) ? 1
                       : (type == TINYGLTF_TYPE_VEC2) ? 2
                       : (type == TINYGLTF_TYPE_VEC3) ? 3
                       : (type == TINYGLTF_TYPE_VEC4 || type == TINYGLTF_TYPE_MAT2) ? 4
                       : (type == TINYGLTF_TYPE_MAT3) ? 9
                                                        : 16;
        if (nc > 4 && ct != TINYGLTF_COMPONENT_TYPE_FLOAT)
            fail(field, who + ": only FLOAT matrices are supported");
        const int cs = component_size(ct);
        const bool norm = a.normalized;
        std::vector<double> out;
        read_accessor(
            ai, uint64_t(cs) * uint64_t(nc), [&](size_t n) { out.resize(n * size_t(nc)); },
            [&](size_t i, const unsigned char* p) {
                for (int c = 0; c < nc; ++c) out[i * size_t(nc) + size_t(c)] = decode_component(p + c * cs, ct, norm);
            },
            [&](size_t i) {
                for (int c = 0; c < nc; ++c) out[i * size_t(nc) + size_t(c)] = 0.0;
            });
        for (size_t i = 0; i < out.size(); ++i)
            if (!std::isfinite(out[i]))
                fail(field, who + " element " + std::to_string(i / size_t(nc)) + " component " +
                                std::to_string(i % size_t(nc)) + " is not finite");
        return out;
    }

    size_t count(int ai) const { return size_t(m_.accessors[size_t(ai)].count); }

    std::vector<uint32_t> read_indices(int ai, const std::string& field) const {
        const auto& a = m_.accessors[size_t(ai)];
        const std::string who = "accessors[" + std::to_string(ai) + "]";
        if (a.type != TINYGLTF_TYPE_SCALAR)
            fail(field, who + " has type " + type_str(a.type) + ", indices need SCALAR");
        const int ct = a.componentType;
        if (ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            fail(field, who + ": componentType " + component_name(ct) +
                            " not allowed for indices (need UNSIGNED_BYTE/SHORT/INT)");
        if (a.normalized) fail(field, who + ": index accessors must not be normalized");
        std::vector<uint32_t> idx;
        read_accessor(
            ai, uint64_t(component_size(ct)), [&](size_t n) { idx.resize(n); }, [&](size_t i, const unsigned char* p) { idx[i] = decode_index(p, ct); },
            [&](size_t i) { idx[i] = 0; });
        return idx;
    }

private:
    const std::string& file_;
    const tinygltf::Model& m_;
    const json& j_;
};

bool finite_mat(const glm::dmat4& m) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!std::isfinite(m[c][r])) return false;
    return true;
}

struct PrimMesh {
    std::shared_ptr<const Mesh> mesh;  // null: nothing to draw
    int material = -1;
    std::string field;                             // "meshes[m].primitives[p]"
    std::vector<std::vector<glm::dvec3>> targets;  // POSITION deltas per morph target (empty: none)
    // Skinning: `influences` joints (4 per JOINTS_n/WEIGHTS_n set) and their
    // normalised weights per vertex.
    size_t influences = 0;
    std::vector<uint32_t> joints;
    std::vector<double> weights;
    uint32_t max_joint = 0;
    size_t max_joint_vertex = 0;
    std::string max_joint_field;
    int64_t zero_weight_vertex = -1;  // first vertex whose weights sum to 0
};

enum class AnimPath { Translation, Rotation, Scale, Weights };

struct Channel {
    int node = -1;
    AnimPath path = AnimPath::Translation;
    anim::Sampler sampler;
};

// Animatable node state (TRS and morph weights).
struct NodePose {
    glm::dvec3 t{0.0}, s{1.0};
    glm::dquat r{1.0, 0.0, 0.0, 0.0};
    std::vector<double> weights;
};

struct SkinData {
    std::vector<int> joints;
    std::vector<glm::dmat4> ibm;  // one per joint
    bool evaluated = false;
    std::vector<glm::dmat4> jm_open, jm_close;  // joint world * inverse bind matrix
};

bool same_positions(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
        if (a[i] != b[i]) return false;
    return true;
}

}  // namespace

// ============================================================================
// append_gltf
// ============================================================================
GltfResult append_gltf(const std::string& path, const GltfOptions& opt, Scene& scene) {
    const std::string& file = path;
    const std::string data = read_file(path, kMaxFileBytes);
    const bool is_glb = data.size() >= 4 && data.compare(0, 4, "glTF") == 0;
    if (!(std::isfinite(opt.time_open) && std::isfinite(opt.time_close) && opt.time_close >= opt.time_open))
        throw GltfOptionError(file, "shutter times must be finite with close >= open");

    GlbInfo glb;
    if (is_glb) glb = parse_glb(data, file);
    const json j = parse_json_strict(is_glb ? glb.json_text : data, file);
    SchemaCheck(file, j).run(is_glb, glb.bin_size, glb.has_bin);

    // ---- tinygltf: buffers (files, data URIs, BIN chunk) --------------------
    tinygltf::TinyGLTF loader;
    tinygltf::FsCallbacks fs;
    fs.FileExists = &fs_exists;
    fs.ExpandFilePath = &fs_expand;
    fs.ReadWholeFile = &fs_read;
    fs.WriteWholeFile = &fs_write;
    fs.user_data = nullptr;
    loader.SetFsCallbacks(fs);
    loader.SetImageLoader(&no_image_load, nullptr);
    tinygltf::Model model;
    std::string err, warn;
    const std::string base_dir = dir_name(path).empty() ? "." : dir_name(path);
    bool ok = false;
    try {
        if (is_glb)
            ok = loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(data.data()),
                                             unsigned(glb.total_length), base_dir);
        else
            ok = loader.LoadASCIIFromString(&model, &err, &warn, data.data(), unsigned(data.size()), base_dir);
    } catch (const std::bad_alloc&) {
        throw;
    } catch (const std::exception& e) {
        err += std::string(e.what()) + "\n";
        ok = false;
    }
    {
        // tinygltf 2.7 wrongly requires skins[].inverseBindMatrices (optional
        // in glTF 2.0: identity matrices); our schema check has vetted skins.
        const std::string spurious = "'inverseBindMatrices' property is missing in Skin.\n";
        for (size_t at; (at = err.find(spurious)) != std::string::npos;) err.erase(at, spurious.size());
    }
    if (!ok || !err.empty()) {
        std::string e = one_line(err);
        if (e.empty()) e = "load failed";
        if (e.size() > 400) e = e.substr(0, 400) + "...";
        throw input_error(file, "", "tinygltf: " + e);
    }
    GltfResult res;
    if (!warn.empty()) {
        std::istringstream ws(warn);
        for (std::string line; std::getline(ws, line);)
            if (!one_line(line).empty()) res.warnings.push_back(file + ": " + one_line(line));
    }
    // Cross-check that tinygltf saw the structure our schema check saw.
    auto jcount = [&](const char* k) { return j.contains(k) ? j[k].size() : size_t(0); };
    bool same = model.accessors.size() == jcount("accessors") && model.bufferViews.size() == jcount("bufferViews") &&
                model.buffers.size() == jcount("buffers") && model.meshes.size() == jcount("meshes") &&
                model.nodes.size() == jcount("nodes") && model.scenes.size() == jcount("scenes") &&
                model.cameras.size() == jcount("cameras") && model.materials.size() == jcount("materials") &&
                model.skins.size() == jcount("skins") && model.animations.size() == jcount("animations");
    for (size_t a = 0; same && a < model.animations.size(); ++a)
        same = model.animations[a].channels.size() == j["animations"][a]["channels"].size() &&
               model.animations[a].samplers.size() == j["animations"][a]["samplers"].size();
    if (!same) throw input_error(file, "", "tinygltf parsed a different structure than the JSON (unsupported content)");

    res.camera_count = model.cameras.size();
    GltfReader rd(file, model, j);
    rd.check_buffers_and_views();

    // ---- meshes: one Mesh per triangle primitive, shared by all instances ----
    std::vector<std::vector<PrimMesh>> prims(model.meshes.size());
    std::vector<size_t> mesh_targets(model.meshes.size(), 0);  // morph targets per mesh
    for (size_t mi = 0; mi < model.meshes.size(); ++mi) {
        const auto& mesh = model.meshes[mi];
        const std::string mp = "meshes[" + std::to_string(mi) + "]";
        prims[mi].resize(mesh.primitives.size());
        mesh_targets[mi] = mesh.primitives.empty() ? 0 : mesh.primitives[0].targets.size();
        for (size_t pi = 0; pi < mesh.primitives.size(); ++pi)
            if (mesh.primitives[pi].targets.size() != mesh_targets[mi])
                throw input_error(file, mp + ".primitives[" + std::to_string(pi) + "].targets",
                                  "has " + std::to_string(mesh.primitives[pi].targets.size()) +
                                      " morph targets, primitives[0] has " + std::to_string(mesh_targets[mi]) +
                                      " (must be equal)");
        if (!mesh.weights.empty() && mesh.weights.size() != mesh_targets[mi])
            throw input_error(file, mp + ".weights",
                              "has " + std::to_string(mesh.weights.size()) + " elements, the mesh has " +
                                  std::to_string(mesh_targets[mi]) + " morph targets");
        for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
            const auto& pr = mesh.primitives[pi];
            const std::string pp = mp + ".primitives[" + std::to_string(pi) + "]";
            const int mode = pr.mode < 0 ? TINYGLTF_MODE_TRIANGLES : pr.mode;
            PrimMesh& pm = prims[mi][pi];
            pm.material = pr.material;
            pm.field = pp;
            if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
                mode != TINYGLTF_MODE_TRIANGLE_FAN)
                continue;  // points / lines: nothing for the depth pipeline
            auto pa = pr.attributes.find("POSITION");
            if (pa == pr.attributes.end()) {
                res.warnings.push_back(file + ": " + pp + ": no POSITION attribute, primitive skipped");
                continue;
            }
            auto out = std::make_shared<Mesh>();
            out->name = (mesh.name.empty() ? "meshes[" + std::to_string(mi) + "]" : mesh.name) + "#" +
                        std::to_string(pi);
            out->positions = rd.read_positions(pa->second, pp + ".attributes.POSITION");
            const size_t nv = out->positions.size();
            std::vector<uint32_t> seq;
            std::string seq_field;
            if (pr.indices >= 0) {
                seq_field = pp + ".indices";
                seq = rd.read_indices(pr.indices, seq_field);
                for (size_t k = 0; k < seq.size(); ++k)
                    if (seq[k] >= nv)
                        throw input_error(file, seq_field,
                                          "index " + std::to_string(seq[k]) + " >= vertex count " +
                                              std::to_string(nv) + " (element " + std::to_string(k) + " of accessors[" +
                                              std::to_string(pr.indices) + "])");
            } else {
                seq_field = pp + ".attributes.POSITION";
                seq.resize(nv);
                for (size_t k = 0; k < nv; ++k) seq[k] = uint32_t(k);
            }
            const size_t n = seq.size();
            auto& I = out->indices;
            if (mode == TINYGLTF_MODE_TRIANGLES) {
                if (n % 3 != 0)
                    throw input_error(file, seq_field,
                                      "TRIANGLES needs a multiple of 3 vertices, got " + std::to_string(n));
                I = std::move(seq);
            } else {
                if (n < 3)
                    throw input_error(file, seq_field,
                                      std::string(mode == TINYGLTF_MODE_TRIANGLE_STRIP ? "TRIANGLE_STRIP" : "TRIANGLE_FAN") +
                                          " needs at least 3 vertices, got " + std::to_string(n));
                I.reserve((n - 2) * 3);
                for (size_t i = 0; i + 2 < n; ++i) {
                    if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
                        // glTF: p_i = {v_i, v_{i+(1+i%2)}, v_{i+(2-i%2)}}
                        I.insert(I.end(), {seq[i], seq[i + 1 + (i & 1)], seq[i + 2 - (i & 1)]});
                    } else {
                        // glTF: p_i = {v_{i+1}, v_{i+2}, v_0}
                        I.insert(I.end(), {seq[i + 1], seq[i + 2], seq[0]});
                    }
                }
            }
            if (I.empty()) continue;

            // Morph targets: POSITION displacements.
            pm.targets.resize(pr.targets.size());
            for (size_t ti = 0; ti < pr.targets.size(); ++ti) {
                auto tp = pr.targets[ti].find("POSITION");
                if (tp == pr.targets[ti].end()) continue;
                const std::string tf = pp + ".targets[" + std::to_string(ti) + "].POSITION";
                pm.targets[ti] = rd.read_positions(tp->second, tf);
                if (pm.targets[ti].size() != nv)
                    throw input_error(file, tf, "accessors[" + std::to_string(tp->second) + "] has count " +
                                                    std::to_string(pm.targets[ti].size()) + ", POSITION has " +
                                                    std::to_string(nv));
            }

            // Skin attributes: JOINTS_n with WEIGHTS_n, n = 0, 1, ...
            for (size_t set = 0;; ++set) {
                const std::string jn = "JOINTS_" + std::to_string(set), wn = "WEIGHTS_" + std::to_string(set);
                auto ja = pr.attributes.find(jn);
                auto wa = pr.attributes.find(wn);
                if (ja == pr.attributes.end() && wa == pr.attributes.end()) break;
                const std::string jf = pp + ".attributes." + jn, wf = pp + ".attributes." + wn;
                if (set >= 16) throw input_error(file, jf, "more than 16 JOINTS_n sets");
                if (ja == pr.attributes.end()) throw input_error(file, wf, jn + " missing (they come in pairs)");
                if (wa == pr.attributes.end()) throw input_error(file, jf, wn + " missing (they come in pairs)");
                const std::vector<double> jv =
                    rd.read_numbers(ja->second, jf, TINYGLTF_TYPE_VEC4,
                                    {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT},
                                    false, "JOINTS");
                const std::vector<double> wv = rd.read_numbers(
                    wa->second, wf, TINYGLTF_TYPE_VEC4,
                    {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                     TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT},
                    true, "WEIGHTS");
                if (jv.size() != 4 * nv)
                    throw input_error(file, jf, "accessors[" + std::to_string(ja->second) + "] has count " +
                                                    std::to_string(jv.size() / 4) + ", POSITION has " +
                                                    std::to_string(nv));
                if (wv.size() != 4 * nv)
                    throw input_error(file, wf, "accessors[" + std::to_string(wa->second) + "] has count " +
                                                    std::to_string(wv.size() / 4) + ", POSITION has " +
                                                    std::to_string(nv));
                for (size_t i = 0; i < wv.size(); ++i)
                    if (wv[i] < 0.0) {
                        std::ostringstream os;
                        os << "weight " << wv[i] << " of vertex " << i / 4 << " is negative";
                        throw input_error(file, wf, os.str());
                    }
                const size_t old = pm.influences, ni = old + 4;
                std::vector<uint32_t> J(nv * ni);
                std::vector<double> W(nv * ni);
                for (size_t v = 0; v < nv; ++v) {
                    for (size_t k = 0; k < old; ++k) {
                        J[v * ni + k] = pm.joints[v * old + k];
                        W[v * ni + k] = pm.weights[v * old + k];
                    }
                    for (size_t k = 0; k < 4; ++k) {
                        const uint32_t jj = uint32_t(jv[v * 4 + k]);
                        J[v * ni + old + k] = jj;
                        W[v * ni + old + k] = wv[v * 4 + k];
                        if (pm.max_joint_field.empty() || jj > pm.max_joint) {
                            pm.max_joint = jj;
                            pm.max_joint_vertex = v;
                            pm.max_joint_field = jf;
                        }
                    }
                }
                pm.joints = std::move(J);
                pm.weights = std::move(W);
                pm.influences = ni;
            }
            if (pm.influences > 0) {
                const size_t ni = pm.influences;
                for (size_t v = 0; v < nv; ++v) {
                    double sum = 0.0;
                    for (size_t k = 0; k < ni; ++k) sum += pm.weights[v * ni + k];
                    if (!(sum > 0.0)) {
                        if (pm.zero_weight_vertex < 0) pm.zero_weight_vertex = int64_t(v);
                        continue;
                    }
                    for (size_t k = 0; k < ni; ++k) pm.weights[v * ni + k] /= sum;
                }
            }
            pm.mesh = std::move(out);
        }
    }

    // ---- cameras: parameter checks beyond the schema -------------------------
    for (size_t ci = 0; ci < model.cameras.size(); ++ci) {
        const auto& c = model.cameras[ci];
        if (c.type == "perspective" && c.perspective.zfar != 0.0 && c.perspective.zfar <= c.perspective.znear)
            throw input_error(file, "cameras[" + std::to_string(ci) + "].perspective.zfar",
                              "must be > znear");
        if (c.type == "orthographic" && c.orthographic.zfar <= c.orthographic.znear)
            throw input_error(file, "cameras[" + std::to_string(ci) + "].orthographic.zfar",
                              "must be > znear");
    }

    // ---- node base poses -------------------------------------------------------
    const size_t nn = model.nodes.size();
    std::vector<NodePose> base(nn);
    std::vector<char> has_matrix(nn, 0);
    std::vector<glm::dmat4> matrix(nn, glm::dmat4(1.0));
    for (size_t ni = 0; ni < nn; ++ni) {
        const auto& n = model.nodes[ni];
        const std::string np = "nodes[" + std::to_string(ni) + "]";
        NodePose& b = base[ni];
        if (n.matrix.size() == 16) {
            has_matrix[ni] = 1;
            matrix[ni] = glm::make_mat4(n.matrix.data());
        } else {
            if (n.translation.size() == 3) b.t = glm::dvec3(n.translation[0], n.translation[1], n.translation[2]);
            if (n.rotation.size() == 4) {
                const glm::dquat q = anim::quat_from_xyzw(n.rotation.data());
                const double len = glm::length(q);
                if (!(len > 1e-12)) throw input_error(file, np + ".rotation", "zero-length quaternion");
                b.r = q / len;
            }
            if (n.scale.size() == 3) b.s = glm::dvec3(n.scale[0], n.scale[1], n.scale[2]);
        }
        const size_t nt = n.mesh >= 0 ? mesh_targets[size_t(n.mesh)] : 0;
        if (!n.weights.empty()) {
            if (n.weights.size() != nt)
                throw input_error(file, np + ".weights",
                                  "has " + std::to_string(n.weights.size()) + " elements, " +
                                      (n.mesh >= 0 ? "meshes[" + std::to_string(n.mesh) + "] has " + std::to_string(nt) +
                                                         " morph targets"
                                                   : std::string("the node has no mesh")));
            b.weights = n.weights;
        } else if (nt > 0) {
            const auto& mw = model.meshes[size_t(n.mesh)].weights;
            b.weights = mw.empty() ? std::vector<double>(nt, 0.0) : mw;
        }
        if (n.skin >= 0 && n.mesh < 0) throw input_error(file, np + ".skin", "a node with a skin needs a mesh");
    }

    // ---- animations: validate all, keep the selected channels ---------------
    const size_t na = model.animations.size();
    for (const auto& a : model.animations) res.animation_names.push_back(a.name);
    std::vector<char> selected(na, 0);
    if (!opt.animation_name.empty()) {
        int found = -1;
        for (size_t a = 0; a < na && found < 0; ++a)
            if (model.animations[a].name == opt.animation_name) found = int(a);
        if (found < 0) {
            std::string names;
            for (size_t a = 0; a < na; ++a)
                names += (a ? ", \"" : "\"") + model.animations[a].name + "\"";
            throw GltfOptionError(file, "no animation named \"" + opt.animation_name + "\" (" +
                                            (na ? "the file has " + names : std::string("the file has no animations")) +
                                            ")");
        }
        selected[size_t(found)] = 1;
    } else if (opt.animation >= 0) {
        if (size_t(opt.animation) >= na)
            throw GltfOptionError(file, "animation index " + std::to_string(opt.animation) + " out of range (" +
                                            std::to_string(na) + " animations)");
        selected[size_t(opt.animation)] = 1;
    } else if (opt.animation == kAllAnimations) {
        std::fill(selected.begin(), selected.end(), 1);
    } else if (opt.animation != kNoAnimation) {
        throw GltfOptionError(file, "bad animation selector " + std::to_string(opt.animation));
    }
    std::vector<Channel> channels;
    for (size_t a = 0; a < na; ++a) {
        const auto& A = model.animations[a];
        const std::string ap = "animations[" + std::to_string(a) + "]";
        std::set<std::pair<int, int>> targeted;
        for (size_t c = 0; c < A.channels.size(); ++c) {
            const auto& ch = A.channels[c];
            const std::string cp = ap + ".channels[" + std::to_string(c) + "]";
            if (ch.target_node < 0) continue;  // target defined by an extension
            if (ch.target_path == "pointer") {
                res.warnings.push_back(file + ": " + cp + ": target path \"pointer\" not supported, channel ignored");
                continue;
            }
            Channel out;
            out.node = ch.target_node;
            const auto& node = model.nodes[size_t(ch.target_node)];
            const std::string tn = "nodes[" + std::to_string(ch.target_node) + "]";
            size_t width = 3;
            int type = TINYGLTF_TYPE_VEC3;
            bool ints_ok = false;
            if (ch.target_path == "translation") {
                out.path = AnimPath::Translation;
            } else if (ch.target_path == "scale") {
                out.path = AnimPath::Scale;
            } else if (ch.target_path == "rotation") {
                out.path = AnimPath::Rotation;
                width = 4;
                type = TINYGLTF_TYPE_VEC4;
                ints_ok = true;
            } else {  // weights (the schema check allows nothing else)
                out.path = AnimPath::Weights;
                width = node.mesh >= 0 ? mesh_targets[size_t(node.mesh)] : 0;
                if (width == 0)
                    throw input_error(file, cp + ".target.path", "weights: " + tn + " has no mesh with morph targets");
                type = TINYGLTF_TYPE_SCALAR;
                ints_ok = true;
            }
            if (out.path != AnimPath::Weights && has_matrix[size_t(ch.target_node)])
                throw input_error(file, cp + ".target.node",
                                  tn + " has a matrix; animated nodes must use translation/rotation/scale");
            if (!targeted.insert({ch.target_node, int(out.path)}).second)
                throw input_error(file, cp + ".target",
                                  tn + " " + ch.target_path + " is animated by another channel of " + ap);
            const auto& S = A.samplers[size_t(ch.sampler)];
            const std::string sp = ap + ".samplers[" + std::to_string(ch.sampler) + "]";
            anim::Sampler& smp = out.sampler;
            if (!anim::parse_interpolation(S.interpolation, smp.interpolation))
                throw input_error(file, sp + ".interpolation",
                                  "invalid value \"" + S.interpolation + "\" (expected LINEAR, STEP, CUBICSPLINE)");
            smp.width = width;
            smp.quaternion = out.path == AnimPath::Rotation;
            smp.times = rd.read_numbers(S.input, sp + ".input", TINYGLTF_TYPE_SCALAR, {TINYGLTF_COMPONENT_TYPE_FLOAT},
                                        false, "animation input");
            for (size_t k = 0; k < smp.times.size(); ++k) {
                std::ostringstream os;
                if (smp.times[k] < 0.0) {
                    os << "keyframe time " << k << " = " << smp.times[k] << " is negative";
                    throw input_error(file, sp + ".input", os.str());
                }
                if (k > 0 && !(smp.times[k] > smp.times[k - 1])) {
                    os << "keyframe times must be strictly increasing (time " << k << " = " << smp.times[k]
                       << " <= time " << k - 1 << " = " << smp.times[k - 1] << ")";
                    throw input_error(file, sp + ".input", os.str());
                }
            }
            if (ints_ok)
                smp.values = rd.read_numbers(
                    S.output, sp + ".output", type,
                    {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                     TINYGLTF_COMPONENT_TYPE_SHORT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT},
                    true, ch.target_path == "rotation" ? "rotation output" : "weights output");
            else
                smp.values = rd.read_numbers(S.output, sp + ".output", type, {TINYGLTF_COMPONENT_TYPE_FLOAT}, false,
                                             ch.target_path == "translation" ? "translation output" : "scale output");
            if (out.path == AnimPath::Weights) {
                // SCALAR accessor holding width values per keyframe element.
                const size_t per = smp.times.size() * (smp.interpolation == anim::Interpolation::CubicSpline ? 3 : 1);
                if (smp.values.size() != per * width) {
                    throw input_error(file, sp + ".output",
                                      "accessors[" + std::to_string(S.output) + "] has count " +
                                          std::to_string(smp.values.size()) + ", " +
                                          anim::interpolation_name(smp.interpolation) + " with " +
                                          std::to_string(smp.times.size()) + " keyframes and " + std::to_string(width) +
                                          " morph targets of " + tn + " needs " + std::to_string(per * width));
                }
            }
            const std::string problem = anim::check_sampler(smp);
            if (!problem.empty()) throw input_error(file, sp + ".output", "accessors[" + std::to_string(S.output) + "] " + problem);
            if (selected[a]) channels.push_back(std::move(out));
        }
        if (selected[a]) res.animations_applied.push_back(int(a));
    }

    // ---- node local matrices at shutter open and close -----------------------
    auto pose_at = [&](double t) {
        std::vector<NodePose> P = base;
        std::vector<double> v;
        for (const auto& ch : channels) {
            v.resize(ch.sampler.width);
            anim::sample(ch.sampler, t, v.data());
            NodePose& p = P[size_t(ch.node)];
            switch (ch.path) {
                case AnimPath::Translation: p.t = glm::dvec3(v[0], v[1], v[2]); break;
                case AnimPath::Scale: p.s = glm::dvec3(v[0], v[1], v[2]); break;
                case AnimPath::Rotation: p.r = anim::quat_from_xyzw(v.data()); break;
                case AnimPath::Weights: p.weights = v; break;
            }
        }
        return P;
    };
    const std::vector<NodePose> pose_open = pose_at(opt.time_open);
    const std::vector<NodePose> pose_close = opt.time_close == opt.time_open ? pose_open : pose_at(opt.time_close);
    auto locals = [&](const std::vector<NodePose>& P) {
        std::vector<glm::dmat4> L(nn);
        for (size_t ni = 0; ni < nn; ++ni) {
            L[ni] = has_matrix[ni] ? matrix[ni] : anim::trs_matrix(P[ni].t, P[ni].r, P[ni].s);
            if (!finite_mat(L[ni])) throw input_error(file, "nodes[" + std::to_string(ni) + "]", "transform is not finite");
        }
        return L;
    };
    const std::vector<glm::dmat4> local_open = locals(pose_open);
    const std::vector<glm::dmat4> local_close = locals(pose_close);

    // ---- skins ------------------------------------------------------------------
    std::vector<SkinData> skins(model.skins.size());
    for (size_t si = 0; si < model.skins.size(); ++si) {
        const auto& sk = model.skins[si];
        const std::string sp = "skins[" + std::to_string(si) + "]";
        skins[si].joints = sk.joints;
        skins[si].ibm.assign(sk.joints.size(), glm::dmat4(1.0));
        if (sk.inverseBindMatrices >= 0) {
            const std::vector<double> m =
                rd.read_numbers(sk.inverseBindMatrices, sp + ".inverseBindMatrices", TINYGLTF_TYPE_MAT4,
                                {TINYGLTF_COMPONENT_TYPE_FLOAT}, false, "inverseBindMatrices");
            if (m.size() / 16 < sk.joints.size())
                throw input_error(file, sp + ".inverseBindMatrices",
                                  "accessors[" + std::to_string(sk.inverseBindMatrices) + "] has count " +
                                      std::to_string(m.size() / 16) + " < joints count " +
                                      std::to_string(sk.joints.size()));
            for (size_t k = 0; k < sk.joints.size(); ++k) skins[si].ibm[k] = glm::make_mat4(&m[16 * k]);
        }
    }
    // Scene-space world matrices of joints, through each node's unique parent.
    std::vector<int> parent(nn, -1);
    std::vector<char> multi_parent(nn, 0);
    for (size_t ni = 0; ni < nn; ++ni)
        for (int c : model.nodes[ni].children) {
            if (parent[size_t(c)] >= 0 && parent[size_t(c)] != int(ni)) multi_parent[size_t(c)] = 1;
            parent[size_t(c)] = int(ni);
        }
    std::vector<glm::dmat4> jw_open(nn), jw_close(nn);
    std::vector<char> jw_done(nn, 0);
    auto joint_world = [&](int node, const std::string& field) {
        std::vector<int> chain;
        for (int cur = node; cur >= 0 && !jw_done[size_t(cur)]; cur = parent[size_t(cur)]) {
            if (multi_parent[size_t(cur)])
                throw input_error(file, field, "nodes[" + std::to_string(cur) +
                                                   "] has several parents; its world matrix is ambiguous");
            if (chain.size() > nn) throw input_error(file, field, "node hierarchy has a cycle");
            chain.push_back(cur);
        }
        for (size_t k = chain.size(); k-- > 0;) {
            const size_t c = size_t(chain[k]);
            const int p = parent[c];
            jw_open[c] = p >= 0 ? jw_open[size_t(p)] * local_open[c] : local_open[c];
            jw_close[c] = p >= 0 ? jw_close[size_t(p)] * local_close[c] : local_close[c];
            if (!finite_mat(jw_open[c]) || !finite_mat(jw_close[c]))
                throw input_error(file, field, "world matrix of nodes[" + std::to_string(c) + "] is not finite");
            jw_done[c] = 1;
        }
    };
    auto evaluate_skin = [&](size_t si) -> SkinData& {
        SkinData& sd = skins[si];
        if (sd.evaluated) return sd;
        sd.jm_open.resize(sd.joints.size());
        sd.jm_close.resize(sd.joints.size());
        for (size_t k = 0; k < sd.joints.size(); ++k) {
            const int jn = sd.joints[k];
            joint_world(jn, "skins[" + std::to_string(si) + "].joints[" + std::to_string(k) + "]");
            sd.jm_open[k] = jw_open[size_t(jn)] * sd.ibm[k];
            sd.jm_close[k] = jw_close[size_t(jn)] * sd.ibm[k];
        }
        sd.evaluated = true;
        return sd;
    };
    // Morphed (weights != null) and/or skinned (jm != null) positions.
    auto deform = [](const PrimMesh& pm, const std::vector<double>* w, const std::vector<glm::dmat4>* jm) {
        std::vector<glm::dvec3> pos = pm.mesh->positions;
        if (w)
            for (size_t ti = 0; ti < pm.targets.size(); ++ti) {
                const double wt = (*w)[ti];
                if (wt == 0.0 || pm.targets[ti].empty()) continue;
                for (size_t v = 0; v < pos.size(); ++v) pos[v] += wt * pm.targets[ti][v];
            }
        if (jm)
            for (size_t v = 0; v < pos.size(); ++v)
                pos[v] = anim::skin_point(pos[v], &pm.joints[v * pm.influences], &pm.weights[v * pm.influences],
                                          pm.influences, *jm);
        return pos;
    };
    auto any_nonzero = [](const std::vector<double>& w) {
        for (double x : w)
            if (x != 0.0) return true;
        return false;
    };

    // ---- roots ----------------------------------------------------------------
    std::vector<int> roots;
    int scene_index = model.defaultScene >= 0 ? model.defaultScene : (model.scenes.empty() ? -1 : 0);
    if (scene_index >= int(model.scenes.size())) throw input_error(file, "scene", "index out of range");
    if (scene_index >= 0) {
        roots = model.scenes[size_t(scene_index)].nodes;
    } else {
        std::vector<char> has_parent(nn, 0);
        for (const auto& n : model.nodes)
            for (int c : n.children) has_parent[size_t(c)] = 1;
        for (size_t i = 0; i < nn; ++i)
            if (!has_parent[i]) roots.push_back(int(i));
        if (nn > 0 && roots.empty()) throw input_error(file, "nodes", "no root node (every node has a parent: cycle)");
    }

    // ---- traversal (iterative DFS, cycle detection along the path) ------------
    const std::string prefix = opt.name_prefix.empty() ? file_stem(path) : opt.name_prefix;
    const glm::dmat4 root_close = opt.root_close ? *opt.root_close : opt.root;
    size_t scene_tris = scene.triangle_count();
    std::vector<char> on_path(nn, 0);
    struct Frame {
        int node;
        glm::dmat4 world, world_close;
        size_t next;
    };
    std::vector<Frame> stack;
    size_t visits = 0;
    auto enter = [&](int ni, const glm::dmat4& parent_world, const glm::dmat4& parent_world_close) {
        if (++visits > kMaxNodeInstances)
            throw input_error(file, "nodes", "hierarchy expands to more than " + std::to_string(kMaxNodeInstances) +
                                                 " node instances");
        const auto& n = model.nodes[size_t(ni)];
        const std::string np = "nodes[" + std::to_string(ni) + "]";
        const glm::dmat4 world = parent_world * local_open[size_t(ni)];
        const glm::dmat4 world_close = parent_world_close * local_close[size_t(ni)];
        if (!finite_mat(world) || !finite_mat(world_close)) throw input_error(file, np, "world matrix is not finite");
        if (n.mesh >= 0) {
            const auto& pm_list = prims[size_t(n.mesh)];
            SkinData* sd = nullptr;
            if (n.skin >= 0) {
                const std::string sf = np + ".skin";
                for (const auto& pm : pm_list) {
                    if (!pm.mesh) continue;
                    if (pm.influences == 0)
                        throw input_error(file, sf, pm.field + " has no JOINTS_0/WEIGHTS_0 for skins[" +
                                                        std::to_string(n.skin) + "]");
                    const size_t nj = model.skins[size_t(n.skin)].joints.size();
                    if (pm.max_joint >= nj)
                        throw input_error(file, pm.max_joint_field,
                                          "joint index " + std::to_string(pm.max_joint) + " >= joints count " +
                                              std::to_string(nj) + " of skins[" + std::to_string(n.skin) +
                                              "] (vertex " + std::to_string(pm.max_joint_vertex) + ", used by " + np +
                                              ")");
                    if (pm.zero_weight_vertex >= 0)
                        throw input_error(file, pm.field + ".attributes.WEIGHTS_0",
                                          "weights of vertex " + std::to_string(pm.zero_weight_vertex) +
                                              " sum to 0 (skinned by " + np + ")");
                }
                sd = &evaluate_skin(size_t(n.skin));
            }
            const std::vector<double>& w_open = pose_open[size_t(ni)].weights;
            const std::vector<double>& w_close = pose_close[size_t(ni)].weights;
            const bool morph_open = any_nonzero(w_open), morph_close = any_nonzero(w_close);
            for (size_t pi = 0; pi < pm_list.size(); ++pi) {
                const PrimMesh& pm = pm_list[pi];
                if (!pm.mesh) continue;
                Draw d;
                if (!sd && !morph_open) {
                    d.mesh = pm.mesh;
                } else {
                    auto m = std::make_shared<Mesh>();
                    m->name = pm.mesh->name;
                    m->positions = deform(pm, morph_open ? &w_open : nullptr, sd ? &sd->jm_open : nullptr);
                    m->indices = pm.mesh->indices;
                    d.mesh = std::move(m);
                }
                if (sd || morph_open || morph_close) {
                    std::vector<glm::dvec3> pc = (!sd && !morph_close)
                                                     ? pm.mesh->positions
                                                     : deform(pm, morph_close ? &w_close : nullptr,
                                                              sd ? &sd->jm_close : nullptr);
                    if (!same_positions(pc, d.mesh->positions)) {
                        auto m = std::make_shared<Mesh>();
                        m->name = pm.mesh->name;
                        m->positions = std::move(pc);
                        m->indices = pm.mesh->indices;
                        d.mesh_close = std::move(m);
                    }
                }
                // Skinned meshes ignore their node's transform (glTF 2.0 §3.7.3.3).
                d.model = sd ? opt.root : world;
                d.model_close = sd ? root_close : world_close;
                d.rigid_motion = d.model_close != d.model;
                d.state = opt.state;
                if (!opt.cull_override) {
                    const int mat = pm.material;
                    d.state.cull = (mat >= 0 && model.materials[size_t(mat)].doubleSided) ? CullMode::None
                                                                                          : CullMode::Back;
                }
                d.name = prefix + "/" + (n.name.empty() ? np : n.name) + "/" + d.mesh->name;
                scene_tris += d.mesh->triangle_count();
                if (scene_tris > kMaxSceneTriangles)
                    throw input_error(file, np, "scene exceeds " + std::to_string(kMaxSceneTriangles) + " triangles");
                res.triangles_added += d.mesh->triangle_count();
                ++res.draws_added;
                if (d.moving()) ++res.moving_draws;
                scene.draws.push_back(std::move(d));
            }
        }
        if (n.camera >= 0) {
            const auto& c = model.cameras[size_t(n.camera)];
            GltfCameraNode cn;
            cn.camera = n.camera;
            cn.node = ni;
            cn.world = world;
            cn.world_close = world_close;
            cn.orthographic = c.type == "orthographic";
            if (cn.orthographic) {
                cn.znear = c.orthographic.znear;
                cn.zfar = c.orthographic.zfar;
            } else {
                cn.yfov = c.perspective.yfov;
                cn.aspect_ratio = c.perspective.aspectRatio;
                cn.znear = c.perspective.znear;
                cn.zfar = c.perspective.zfar;
            }
            res.cameras.push_back(cn);
        }
        on_path[size_t(ni)] = 1;
        stack.push_back({ni, world, world_close, 0});
    };
    for (size_t ri = 0; ri < roots.size(); ++ri) {
        enter(roots[ri], opt.root, root_close);
        while (!stack.empty()) {
            Frame& f = stack.back();
            const auto& ch = model.nodes[size_t(f.node)].children;
            if (f.next < ch.size()) {
                const size_t k = f.next++;
                const int c = ch[k];
                if (on_path[size_t(c)])
                    throw input_error(file, "nodes[" + std::to_string(f.node) + "].children[" + std::to_string(k) + "]",
                                      "node " + std::to_string(c) + " is its own ancestor (cycle)");
                const glm::dmat4 w = f.world, wc = f.world_close;  // f may move when the stack grows
                enter(c, w, wc);
            } else {
                on_path[size_t(f.node)] = 0;
                stack.pop_back();
            }
        }
    }
    return res;
}

void append_gltf(const std::string& path, const glm::dmat4& root, const RenderState& state, Scene& scene,
                 bool* has_camera_out, Camera* camera_out, double aspect) {
    GltfOptions o;
    o.root = root;
    o.state = state;
    const GltfResult r = append_gltf(path, o, scene);
    if (has_camera_out) *has_camera_out = !r.cameras.empty();
    if (camera_out && !r.cameras.empty()) *camera_out = make_gltf_camera(r.cameras.front(), aspect, path);
}

namespace {

// View matrix of a camera node: inverse of its world matrix without scale.
glm::dmat4 camera_view(const glm::dmat4& world, int node, const std::string& file) {
    const glm::dvec3 c0(world[0]), c1(world[1]), c2(world[2]), t(world[3]);
    const double l0 = glm::length(c0), l2 = glm::length(c2);
    if (!(l0 > 1e-12) || !(l2 > 1e-12) || !(glm::length(c1) > 1e-12))
        throw input_error(file, "nodes[" + std::to_string(node) + "]", "camera node transform is degenerate");
    const glm::dvec3 z = c2 / l2;
    glm::dvec3 x = c0 - glm::dot(c0, z) * z;
    if (!(glm::length(x) > 1e-9 * l0))
        throw input_error(file, "nodes[" + std::to_string(node) + "]", "camera node transform is degenerate");
    x = glm::normalize(x);
    const glm::dvec3 y = glm::cross(z, x);
    glm::dmat4 frame(1.0);
    frame[0] = glm::dvec4(x, 0.0);
    frame[1] = glm::dvec4(y, 0.0);
    frame[2] = glm::dvec4(z, 0.0);
    frame[3] = glm::dvec4(t, 1.0);
    return glm::inverse(frame);
}

}  // namespace

Camera make_gltf_camera(const GltfCameraNode& cn, double aspect, const std::string& file) {
    const std::string cp = "cameras[" + std::to_string(cn.camera) + "]";
    if (cn.orthographic) throw input_error(file, cp, "orthographic cameras are not supported");
    const double a = cn.aspect_ratio > 0.0 ? cn.aspect_ratio : aspect;
    if (!(a > 0.0) || !std::isfinite(a)) throw input_error(file, cp, "no valid aspect ratio");
    Camera cam;
    cam.view = camera_view(cn.world, cn.node, file);
    cam.view_close = cn.world_close == cn.world ? cam.view : camera_view(cn.world_close, cn.node, file);
    cam.moving = cam.view_close != cam.view;
    cam.znear = cn.znear;
    cam.zfar = cn.zfar;
    cam.yfov_rad = cn.yfov;
    cam.proj = make_perspective_d3d(cn.yfov, a, cn.znear, cn.zfar);
    return cam;
}

// ============================================================================
// Bounds and auto framing
// ============================================================================
bool scene_bounds(const Scene& scene, glm::dvec3& lo, glm::dvec3& hi) {
    lo = glm::dvec3(HUGE_VAL);
    hi = glm::dvec3(-HUGE_VAL);
    bool any = false;
    std::unordered_map<const Mesh*, std::pair<glm::dvec3, glm::dvec3>> cache;  // local bounds per mesh
    for (const auto& d : scene.draws) {
        if (!d.mesh || d.mesh->triangle_count() == 0) continue;
        auto it = cache.find(d.mesh.get());
        if (it == cache.end()) {
            glm::dvec3 a(HUGE_VAL), b(-HUGE_VAL);
            for (uint32_t i : d.mesh->indices) {
                a = glm::min(a, d.mesh->positions[i]);
                b = glm::max(b, d.mesh->positions[i]);
            }
            it = cache.emplace(d.mesh.get(), std::make_pair(a, b)).first;
        }
        auto add = [&](const glm::dvec3& mlo, const glm::dvec3& mhi, const glm::dmat4& model) {
            for (int k = 0; k < 8; ++k) {
                const glm::dvec3 p((k & 1) ? mhi.x : mlo.x, (k & 2) ? mhi.y : mlo.y, (k & 4) ? mhi.z : mlo.z);
                const glm::dvec4 w = model * glm::dvec4(p, 1.0);
                const glm::dvec3 q = glm::dvec3(w) / (w.w != 0.0 ? w.w : 1.0);
                lo = glm::min(lo, q);
                hi = glm::max(hi, q);
            }
        };
        add(it->second.first, it->second.second, d.model);
        if (d.mesh_close) {
            glm::dvec3 a(HUGE_VAL), b(-HUGE_VAL);
            for (uint32_t i : d.mesh_close->indices) {
                a = glm::min(a, d.mesh_close->positions[i]);
                b = glm::max(b, d.mesh_close->positions[i]);
            }
            add(a, b, d.model_close);
        } else if (d.rigid_motion) {
            add(it->second.first, it->second.second, d.model_close);
        }
        any = true;
    }
    return any;
}

Camera auto_frame_camera(const Scene& scene, double aspect, const std::string& file, double yfov_rad,
                         const glm::dvec3& direction) {
    glm::dvec3 lo, hi;
    if (!scene_bounds(scene, lo, hi)) throw input_error(file, "camera", "cannot auto-frame a scene without triangles");
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(lo[a]) || !std::isfinite(hi[a])) throw input_error(file, "camera", "scene bounds are not finite");
    const glm::dvec3 centre = 0.5 * (lo + hi);
    double radius = 0.5 * glm::length(hi - lo);
    if (!(radius > 0.0)) radius = 1.0;
    glm::dvec3 dir = direction;
    if (!(glm::length(dir) > 0.0)) dir = glm::dvec3(1.0, 0.8, 1.6);
    dir = glm::normalize(dir);
    const double xfov = 2.0 * std::atan(std::tan(0.5 * yfov_rad) * aspect);
    const double half = 0.5 * std::min(yfov_rad, xfov);
    const double dist = 1.05 * radius / std::sin(half);
    const glm::dvec3 eye = centre + dir * dist;
    glm::dvec3 up(0.0, 1.0, 0.0);
    if (std::fabs(glm::dot(up, dir)) > 0.999) up = glm::dvec3(0.0, 0.0, -1.0);
    Camera cam;
    cam.view = make_look_at(eye, centre, up);
    cam.view_close = cam.view;
    cam.znear = std::max(dist - 1.5 * radius, 0.001 * dist);
    cam.zfar = dist + 1.5 * radius;
    cam.yfov_rad = yfov_rad;
    cam.proj = make_perspective_d3d(yfov_rad, aspect, cam.znear, cam.zfar);
    return cam;
}

}  // namespace stochz
