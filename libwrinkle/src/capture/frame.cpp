#include "wrinkle/capture/frame.hpp"

#include <sstream>

namespace wrinkle {

const char* toString(FrameStatus s) {
    switch (s) {
        case FrameStatus::kOk: return "ok";
        case FrameStatus::kDropped: return "dropped";
        case FrameStatus::kCorrupt: return "corrupt";
    }
    return "unknown";
}

std::string SourceStats::report() const {
    std::ostringstream os;
    os << "delivered " << delivered << ", dropped " << dropped << ", corrupt " << corrupt << ", unmatched "
       << unmatched << ", no rgb " << noRgb;
    if (skipped > 0) os << ", skipped " << skipped;
    return os.str();
}

void SourceStats::note(const std::string& line) {
    if (notes.size() >= 100) return;
    for (const auto& n : notes)
        if (n == line) return;
    notes.push_back(line);
}

void FrameSource::count(const Frame& frame) {
    ++stats_.delivered;
    if (frame.status == FrameStatus::kDropped) ++stats_.dropped;
    if (frame.status == FrameStatus::kCorrupt) ++stats_.corrupt;
    if (frame.status == FrameStatus::kOk && frame.rgb.empty()) ++stats_.noRgb;
    if (frame.status != FrameStatus::kOk && stats_.problems.size() < 100)
        stats_.problems.push_back("frame " + std::to_string(frame.index) + ": " + toString(frame.status) + ": " +
                                  frame.message);
}

}  // namespace wrinkle
