#include "tlm/capture_format.h"

#include <cinttypes>
#include <fstream>
#include <sstream>

#include "rtl_models/errors.h"

namespace stochz::capfmt {

const char* op_name(Op op) {
    static const char* names[kOps] = {"b_transport", "transport_dbg", "setup",      "flush",       "finish",
                                      "write_timing", "drop",         "evict",      "load",        "store",
                                      "begin_tile",   "end_tile",     "merge_function"};
    const int i = int(op);
    return i >= 0 && i < kOps ? names[i] : "unknown";
}

std::string Field::text() const {
    char b[64];
    switch (kind) {
        case FieldKind::Unsigned: std::snprintf(b, sizeof b, "%" PRIu64, bits); break;
        case FieldKind::Signed: std::snprintf(b, sizeof b, "%" PRId64, int64_t(bits)); break;
        case FieldKind::Float: {
            float f;
            const uint32_t w = uint32_t(bits);
            std::memcpy(&f, &w, 4);
            std::snprintf(b, sizeof b, "%.9g (0x%08x)", double(f), w);
            break;
        }
        case FieldKind::Double: {
            double d;
            std::memcpy(&d, &bits, 8);
            std::snprintf(b, sizeof b, "%.17g", d);
            break;
        }
        case FieldKind::Time: std::snprintf(b, sizeof b, "%.3f ns", double(bits) / 1000.0); break;
        case FieldKind::Word: std::snprintf(b, sizeof b, "0x%08" PRIx64, bits); break;
        case FieldKind::Byte: std::snprintf(b, sizeof b, "0x%02" PRIx64, bits); break;
    }
    return b;
}

uint32_t crc32_update(uint32_t crc, const void* data, size_t n) {
    // CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), as zlib's crc32().
    static uint32_t table[256];
    static bool init = false;
    if (!init) {
        for (uint32_t i = 0; i < 256; ++i) {
            uint32_t c = i;
            for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
            table[i] = c;
        }
        init = true;
    }
    const uint8_t* p = static_cast<const uint8_t*>(data);
    crc = ~crc;
    for (size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xff] ^ (crc >> 8);
    return ~crc;
}

// ---- writer ---------------------------------------------------------------------

Writer::Writer(const std::string& path, const nlohmann::json& header, const Bytes& context) : path_(path) {
    f_ = std::fopen(path.c_str(), "wb");
    if (!f_) throw input_error(path, "", "cannot create the capture file");
    std::setvbuf(f_, nullptr, _IOFBF, 1 << 18);
    put(kMagic, 8);
    const uint32_t v = kVersion;
    put(&v, 4);
    const std::string h = header.dump();
    const uint32_t hl = uint32_t(h.size());
    put(&hl, 4);
    put(h.data(), h.size());
    const uint32_t cl = uint32_t(context.size());
    put(&cl, 4);
    put(context.data(), context.size());
}

Writer::~Writer() {
    if (f_) std::fclose(f_);  // not closed properly: the file stays without its trailer (truncated)
}

void Writer::put(const void* p, size_t n) {
    if (n && std::fwrite(p, 1, n, f_) != n) throw std::runtime_error("cannot write " + path_);
    crc_ = crc32_update(crc_, p, n);
    bytes_ += n;
}

void Writer::write(const Record& r) {
    buf_.clear();
    Enc e{buf_};
    e.b.push_back(uint8_t(r.op));
    if (r.op == Op::Setup) {
        e.blob(r.req.data(), r.req.size());
    } else {
        e.u(r.seq_begin - last_seq_);
        e.u(r.seq_end - r.seq_begin);
        e.u(r.now - last_now_);
        e.u(r.delay_in);
        e.u(r.delay_out);
        e.blob(r.req.data(), r.req.size());
        e.blob(r.resp.data(), r.resp.size());
        last_seq_ = r.seq_begin;
        last_now_ = r.now;
        ++count_;
    }
    uint8_t len[10];
    size_t k = 0;
    for (uint64_t v = buf_.size(); ; v >>= 7) {
        len[k++] = uint8_t(v & 0x7f) | (v >= 0x80 ? 0x80 : 0);
        if (v < 0x80) break;
    }
    put(len, k);
    put(buf_.data(), buf_.size());
}

void Writer::close() {
    if (!f_) return;
    const uint8_t zero = 0;
    put(&zero, 1);
    const uint64_t c = count_;
    put(&c, 8);
    const uint32_t crc = crc_;
    if (std::fwrite(&crc, 1, 4, f_) != 4 || std::fclose(f_) != 0) {
        f_ = nullptr;
        throw std::runtime_error("cannot write " + path_);
    }
    bytes_ += 4;
    f_ = nullptr;
}

// ---- reader ---------------------------------------------------------------------

namespace {

std::string at_byte(uint64_t off) { return "byte " + std::to_string(off); }

}  // namespace

LinkFile read_file(const std::string& path) {
    LinkFile lf;
    lf.path = path;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw input_error(path, "", "cannot read the capture file");
    std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const uint8_t* base = reinterpret_cast<const uint8_t*>(data.data());
    const uint64_t size = data.size();
    auto need = [&](uint64_t off, uint64_t n, const std::string& what) {
        if (off + n > size || off + n < off)
            throw input_error(path, what, "truncated: ends at byte " + std::to_string(size) + ", needs " +
                                              std::to_string(off + n));
    };
    need(0, 12, "header");
    if (std::memcmp(base, kMagic, 8) != 0) throw input_error(path, "magic", "not a stochz capture file");
    uint32_t version;
    std::memcpy(&version, base + 8, 4);
    if (version != kVersion)
        throw input_error(path, "version", "capture format version " + std::to_string(version) +
                                               " is not supported (this stochz reads version " +
                                               std::to_string(kVersion) + ")");
    uint64_t off = 12;
    uint32_t hl;
    need(off, 4, "header");
    std::memcpy(&hl, base + off, 4);
    off += 4;
    need(off, hl, "header");
    try {
        lf.header = nlohmann::json::parse(data.begin() + long(off), data.begin() + long(off + hl));
    } catch (const std::exception&) {
        throw input_error(path, "header", "corrupt: the JSON header does not parse");
    }
    if (!lf.header.is_object() || !lf.header.contains("link") || !lf.header["link"].is_string())
        throw input_error(path, "header", "corrupt: no link name in the header");
    off += hl;
    uint32_t cl;
    need(off, 4, "context");
    std::memcpy(&cl, base + off, 4);
    off += 4;
    need(off, cl, "context");
    lf.context.assign(base + off, base + off + cl);
    off += cl;

    // First pass: the record frames up to the end marker, then count and CRC,
    // so that a damaged byte anywhere is reported as corruption before any
    // record is interpreted.
    struct Frame { uint64_t off, len; };
    std::vector<Frame> frames;
    for (;;) {
        Dec d{base + off, base + size};
        uint64_t len;
        try {
            len = d.u();
        } catch (const DecodeError&) {
            throw input_error(path, "record " + std::to_string(frames.size()),
                              "truncated at " + at_byte(off) + ": the file ends inside a record length");
        }
        const uint64_t body = uint64_t(d.p - base);
        if (len == 0) { off = body; break; }
        if (len > size - body)
            throw input_error(path, "record " + std::to_string(frames.size()),
                              "truncated at " + at_byte(off) + ": record of " + std::to_string(len) +
                                  " bytes runs past the end of the file (" + std::to_string(size) + " bytes)");
        frames.push_back({body, len});
        off = body + len;
    }
    need(off, 12, "trailer");
    uint64_t count;
    uint32_t crc_stored;
    std::memcpy(&count, base + off, 8);
    std::memcpy(&crc_stored, base + off + 8, 4);
    const uint32_t crc = crc32_update(0, base, size_t(off + 8));
    if (crc != crc_stored) {
        char b[96];
        std::snprintf(b, sizeof b, "corrupt: CRC-32 mismatch (stored %08x, computed %08x)", crc_stored, crc);
        throw input_error(path, "trailer", b);
    }
    if (off + 12 != size)
        throw input_error(path, "trailer", "corrupt: " + std::to_string(size - off - 12) + " bytes after the trailer");

    // Second pass: decode.
    uint64_t last_seq = 0, last_now = 0;
    std::shared_ptr<const Bytes> setup;
    for (size_t i = 0; i < frames.size(); ++i) {
        Dec d{base + frames[i].off, base + frames[i].off + frames[i].len};
        try {
            if (frames[i].len < 1) throw DecodeError("empty record");
            const uint8_t op = *d.p++;
            if (op >= kOps) throw DecodeError("unknown operation " + std::to_string(op));
            if (Op(op) == Op::Setup) {
                setup = std::make_shared<const Bytes>(d.blob());
            } else {
                Record r;
                r.op = Op(op);
                r.seq_begin = last_seq + d.u();
                r.seq_end = r.seq_begin + d.u();
                r.now = last_now + d.u();
                r.delay_in = d.u();
                r.delay_out = d.u();
                r.req = d.blob();
                r.resp = d.blob();
                r.setup = setup;
                r.index = lf.records.size();
                r.file_offset = frames[i].off;
                last_seq = r.seq_begin;
                last_now = r.now;
                lf.records.push_back(std::move(r));
            }
            if (!d.done()) throw DecodeError("bytes left over at its end");
        } catch (const DecodeError& e) {
            throw input_error(path, "record " + std::to_string(i), std::string("corrupt at ") +
                                                                      at_byte(frames[i].off) + ": " + e.what());
        }
    }
    if (count != lf.records.size())
        throw input_error(path, "trailer", "corrupt: the trailer counts " + std::to_string(count) + " records, the file holds " +
                                               std::to_string(lf.records.size()));
    return lf;
}

}  // namespace stochz::capfmt
