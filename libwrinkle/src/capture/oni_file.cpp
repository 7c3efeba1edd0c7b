// .oni record scanner and the cropping repair (see capture/oni_file.hpp).
// Written from the record layout of OpenNI2 2.2's recorder; little-endian files.
#include "wrinkle/capture/oni_file.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>

#include "wrinkle/error.hpp"

namespace wrinkle {
namespace {

constexpr uint32_t kRecordMagic = 0x0052494E;  // "NIR\0"
constexpr size_t kFileHeaderSize = 24;         // "NI10", version (8), max timestamp (8), max node id (4)
constexpr size_t kRecordHeaderSize = 28;       // magic, type, node, fields size, payload size (5 x 4), undo pos (8)
constexpr size_t kSeekEntrySize = 20;          // timestamp (8), configuration id (4), file position (8), packed
constexpr uint32_t kMaxRecordBytes = 512u << 20;

enum RecordType : uint32_t {
    kNodeAdded104 = 0x02,
    kIntProperty = 0x03,
    kRealProperty = 0x04,
    kStringProperty = 0x05,
    kGeneralProperty = 0x06,
    kNodeRemoved = 0x07,
    kNewData = 0x0A,
    kEnd = 0x0B,
    kNodeAdded105 = 0x0C,
    kNodeAdded = 0x0D,
    kSeekTable = 0x0E,
};

template <typename T>
T get(const std::vector<char>& b, size_t at) {
    T v{};
    if (at + sizeof(T) <= b.size()) std::memcpy(&v, b.data() + at, sizeof(T));
    return v;
}
template <typename T>
void put(std::vector<char>& b, size_t at, T v) {
    if (at + sizeof(T) <= b.size()) std::memcpy(b.data() + at, &v, sizeof(T));
}

struct Header {
    uint32_t magic = 0, type = 0, node = 0, fieldsSize = 0, payloadSize = 0;
    uint64_t undo = 0;
    uint64_t size() const { return uint64_t(fieldsSize) + payloadSize; }
};

Header parseHeader(const char* p) {
    Header h;
    std::memcpy(&h.magic, p, 4);
    std::memcpy(&h.type, p + 4, 4);
    std::memcpy(&h.node, p + 8, 4);
    std::memcpy(&h.fieldsSize, p + 12, 4);
    std::memcpy(&h.payloadSize, p + 16, 4);
    std::memcpy(&h.undo, p + 20, 8);
    return h;
}

bool isNodeAdded(uint32_t t) { return t == kNodeAdded || t == kNodeAdded105 || t == kNodeAdded104; }

// The length-prefixed string at `at` in a record's fields ("" when malformed).
std::string fieldString(const std::vector<char>& rec, size_t at) {
    const uint32_t n = get<uint32_t>(rec, at);
    if (n == 0 || at + 4 + n > rec.size()) return {};
    return std::string(rec.data() + at + 4, strnlen(rec.data() + at + 4, n));
}

// Reads records one at a time (header first, so a truncated file is found
// before a large read), with the offset of each.
class RecordReader {
public:
    explicit RecordReader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
        if (!in_) throw IoError(fileMessage(path, "cannot open the recording"));
        in_.seekg(0, std::ios::end);
        size_ = static_cast<uint64_t>(in_.tellg());
        in_.seekg(0);
        header_.resize(kFileHeaderSize);
        if (size_ < kFileHeaderSize || !in_.read(header_.data(), std::streamsize(kFileHeaderSize)) ||
            std::memcmp(header_.data(), "NI10", 4) != 0)
            throw IoError(fileMessage(path, "not an OpenNI2 .oni recording (no 'NI10' file header)"));
        pos_ = kFileHeaderSize;
    }
    // Next record into `rec` (header + fields + payload) with `headerOnly` skipping
    // the payload of data records; false after the END record.
    bool next(Header& h, std::vector<char>& rec, uint64_t& at, bool wantPayload) {
        if (ended_) return false;
        at = pos_;
        if (pos_ == size_)
            throw IoError(fileMessage(path_, "unfinished recording: no end record after " + std::to_string(records_) +
                                                 " records (the recorder was stopped without closing the file)"));
        if (pos_ + kRecordHeaderSize > size_) truncated(pos_, kRecordHeaderSize);
        char hb[kRecordHeaderSize];
        in_.seekg(std::streamoff(pos_));
        if (!in_.read(hb, kRecordHeaderSize)) throw IoError(fileMessage(path_, "read failed at byte " + std::to_string(pos_)));
        h = parseHeader(hb);
        if (h.magic != kRecordMagic)
            throw IoError(fileMessage(path_, "corrupt recording: no record at byte " + std::to_string(pos_) +
                                                 (records_ == 0 ? " (not an .oni file?)" : "")));
        if (h.fieldsSize < kRecordHeaderSize || h.fieldsSize > kMaxRecordBytes || h.payloadSize > kMaxRecordBytes)
            throw IoError(fileMessage(path_, "corrupt recording: record at byte " + std::to_string(pos_) +
                                                 " has impossible sizes"));
        if (pos_ + h.size() > size_) truncated(pos_, h.size());
        const bool payload = wantPayload || h.type == kSeekTable;
        rec.resize(payload ? size_t(h.size()) : size_t(h.fieldsSize));
        std::memcpy(rec.data(), hb, kRecordHeaderSize);
        if (rec.size() > kRecordHeaderSize &&
            !in_.read(rec.data() + kRecordHeaderSize, std::streamsize(rec.size() - kRecordHeaderSize)))
            throw IoError(fileMessage(path_, "read failed at byte " + std::to_string(pos_)));
        pos_ += h.size();
        ++records_;
        if (h.type == kEnd) ended_ = true;
        return true;
    }
    const std::vector<char>& fileHeader() const { return header_; }
    uint64_t size() const { return size_; }
    uint64_t endOffset() const { return pos_; }

private:
    [[noreturn]] void truncated(uint64_t at, uint64_t need) const {
        throw IoError(fileMessage(path_, "truncated recording: the record at byte " + std::to_string(at) + " needs " +
                                             std::to_string(need) + " bytes but the file ends at " +
                                             std::to_string(size_)));
    }
    std::string path_;
    std::ifstream in_;
    std::vector<char> header_;
    uint64_t size_ = 0, pos_ = 0;
    long long records_ = 0;
    bool ended_ = false;
};

std::string kindOf(uint32_t nodeType) {
    switch (nodeType) {
        case 2: return "depth";
        case 3: return "color";
        case 5: return "ir";
        default: return "other";
    }
}

}  // namespace

long long OniFileInfo::frames(const std::string& kind) const {
    for (const auto& s : streams)
        if (s.kind == kind) return s.frames;
    return 0;
}

bool OniFileInfo::needsCroppingRepair() const {
    return std::any_of(streams.begin(), streams.end(),
                       [](const OniStreamInfo& s) { return s.kind != "other" && !s.hasCropping; });
}

OniFileInfo inspectOniFile(const std::string& path) {
    RecordReader r(path);
    OniFileInfo info;
    info.bytes = r.size();
    std::map<uint32_t, size_t> byNode;
    Header h;
    std::vector<char> rec;
    uint64_t at = 0;
    while (r.next(h, rec, at, false)) {
        if (isNodeAdded(h.type)) {
            OniStreamInfo s;
            s.nodeId = h.node;
            const std::string name = fieldString(rec, kRecordHeaderSize);
            const size_t after = kRecordHeaderSize + 4 + get<uint32_t>(rec, kRecordHeaderSize);
            s.kind = kindOf(get<uint32_t>(rec, after));
            const uint32_t codec = get<uint32_t>(rec, after + 4);
            s.codec.assign(reinterpret_cast<const char*>(&codec), 4);
            if (name.empty()) throw IoError(fileMessage(path, "corrupt recording: stream record at byte " + std::to_string(at)));
            byNode[h.node] = info.streams.size();
            info.streams.push_back(s);
        } else if (h.type == kNewData) {
            auto it = byNode.find(h.node);
            if (it != byNode.end()) ++info.streams[it->second].frames;
        } else if (h.type == kGeneralProperty && fieldString(rec, kRecordHeaderSize) == "xnCropping") {
            auto it = byNode.find(h.node);
            if (it != byNode.end()) info.streams[it->second].hasCropping = true;
        }
    }
    if (info.frames("depth") == 0) {
        const bool anyDepth = std::any_of(info.streams.begin(), info.streams.end(),
                                          [](const OniStreamInfo& s) { return s.kind == "depth"; });
        throw IoError(fileMessage(path, anyDepth ? "the recording holds no depth frames" : "the recording has no depth stream"));
    }
    return info;
}

int addOniCropping(const std::string& in, const std::string& out) {
    // Pass 1: where the new records go (right after each node record lacking one).
    const OniFileInfo info = inspectOniFile(in);
    std::vector<uint32_t> missing;
    for (const auto& s : info.streams)
        if (s.kind != "other" && !s.hasCropping) missing.push_back(s.nodeId);

    auto propertyRecord = [](uint32_t node) {
        // General property "xnCropping" = {enabled (4), x, y, width, height (4 x 2)}, all 0: cropping off.
        static const char name[] = "xnCropping";
        const uint32_t nameLen = sizeof name, dataLen = 12;
        std::vector<char> rec(kRecordHeaderSize + 4 + nameLen + 4 + dataLen, 0);
        put<uint32_t>(rec, 0, kRecordMagic);
        put<uint32_t>(rec, 4, kGeneralProperty);
        put<uint32_t>(rec, 8, node);
        put<uint32_t>(rec, 12, uint32_t(rec.size()));
        put<uint32_t>(rec, 16, 0);
        put<uint64_t>(rec, 20, 0);
        put<uint32_t>(rec, kRecordHeaderSize, nameLen);
        std::memcpy(rec.data() + kRecordHeaderSize + 4, name, nameLen);
        put<uint32_t>(rec, kRecordHeaderSize + 4 + nameLen, dataLen);
        return rec;
    };
    std::vector<std::pair<uint64_t, uint64_t>> inserts;  // (original offset the record goes before, its size)
    {
        RecordReader r(in);
        Header h;
        std::vector<char> rec;
        uint64_t at = 0;
        while (r.next(h, rec, at, false))
            if (isNodeAdded(h.type) && std::find(missing.begin(), missing.end(), h.node) != missing.end())
                inserts.emplace_back(at + h.size(), propertyRecord(h.node).size());
    }
    auto shifted = [&](uint64_t pos) {
        if (pos == 0) return pos;  // "none"
        uint64_t d = 0;
        for (const auto& [where, size] : inserts)
            if (pos >= where) d += size;
        return pos + d;
    };

    // Pass 2: copy with the insertions and every stored file position moved.
    RecordReader r(in);
    std::ofstream os(out, std::ios::binary | std::ios::trunc);
    if (!os) throw IoError(fileMessage(out, "cannot create"));
    os.write(r.fileHeader().data(), std::streamsize(r.fileHeader().size()));
    Header h;
    std::vector<char> rec;
    uint64_t at = 0;
    int added = 0;
    while (r.next(h, rec, at, true)) {
        put<uint64_t>(rec, 20, shifted(h.undo));
        if (h.type == kNodeAdded && h.fieldsSize >= kRecordHeaderSize + 8)
            put<uint64_t>(rec, h.fieldsSize - 8, shifted(get<uint64_t>(rec, h.fieldsSize - 8)));  // seek table position
        if (h.type == kSeekTable)
            for (size_t e = 0; (e + 1) * kSeekEntrySize <= h.payloadSize; ++e) {
                const size_t p = h.fieldsSize + e * kSeekEntrySize + 12;
                put<uint64_t>(rec, p, shifted(get<uint64_t>(rec, p)));
            }
        os.write(rec.data(), std::streamsize(rec.size()));
        if (isNodeAdded(h.type) && std::find(missing.begin(), missing.end(), h.node) != missing.end()) {
            const auto p = propertyRecord(h.node);
            os.write(p.data(), std::streamsize(p.size()));
            ++added;
        }
    }
    os.close();
    if (!os) throw IoError(fileMessage(out, "write failed (disk full?)"));
    return added;
}

}  // namespace wrinkle
