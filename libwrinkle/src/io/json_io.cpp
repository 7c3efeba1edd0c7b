#include "wrinkle/io/json_io.hpp"

#include <cerrno>
#include <cstring>

#include <chrono>
#include <ctime>
#include <fstream>
#include <sstream>

#include "wrinkle/config.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"

namespace wrinkle {

nlohmann::json readJson(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw IoError(fileMessage(path, "cannot open JSON file"));
    try {
        return nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
        // parse_error, and out_of_range for numbers that overflow (found by fuzz_json).
        throw InvalidInputError(fileMessage(path, std::string("invalid JSON: ") + e.what()));
    }
}

void writeJson(const std::string& path, const nlohmann::json& value) {
    writeAtomically(path, [&](const std::string& tmp) {
        std::ofstream out(tmp);
        out << value.dump(2) << "\n";
        out.close();  // a full disk shows here at the latest
        if (!out) throw IoError(fileMessage(path, std::string("write failed: ") + std::strerror(errno ? errno : EIO)));
    });
}

void requireKeys(const nlohmann::json& object, const std::vector<std::string>& keys, const std::string& what) {
    if (!object.is_object()) throw InvalidInputError(what + ": expected a JSON object");
    for (const auto& k : keys)
        if (!object.contains(k)) throw InvalidInputError(what + ": missing key '" + k + "'");
}

nlohmann::json provenance(const std::string& tool) {
    const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm tm{};
    gmtime_r(&now, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return {{"library", "libwrinkle"}, {"version", WRINKLE_VERSION_STRING}, {"tool", tool}, {"time", buf}};
}

}  // namespace wrinkle
