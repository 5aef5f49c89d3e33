#pragma once
// The files of a finished study point (grandis study, points/ID.json and points/ID.csv)
// and the small JSON readers the subcommands share: the JSON is flat text written by
// the program itself, sealed by the FNV-1a hash of its text ({..., "check": "<hash>"}),
// and names the FNV-1a hash of its CSV (csv_fnv1a64).

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <string>

#include <grandis/dem/io.hpp>

namespace grandis::cli {

/// 16 lower-case hex digits.
inline std::string hex64(std::uint64_t h) {
    char buf[20];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}

/// The whole file, or an empty string where it cannot be read.
inline std::string read_file(const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    if (!f) return {};
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

/// The quoted string value of "key" in a flat JSON text written by this program.
inline std::optional<std::string> json_string(const std::string& json, const std::string& key) {
    const std::string pat = "\"" + key + "\": \"";
    const auto p = json.find(pat);
    if (p == std::string::npos) return std::nullopt;
    const auto b = p + pat.size(), e = json.find('"', b);
    if (e == std::string::npos) return std::nullopt;
    return json.substr(b, e - b);
}

/// Every key of a JSON text (at any depth) whose value is a finite number; null, strings
/// and objects are skipped. A key that occurs twice keeps its last number.
inline std::map<std::string, double> json_numbers(const std::string& text) {
    std::map<std::string, double> out;
    for (std::size_t pos = text.find('"'); pos != std::string::npos; pos = text.find('"', pos)) {
        const std::size_t close = text.find('"', pos + 1);
        if (close == std::string::npos) break;
        const std::string key = text.substr(pos + 1, close - pos - 1);
        std::size_t q = close + 1;
        while (q < text.size() && (text[q] == ' ' || text[q] == '\t')) ++q;
        if (q < text.size() && text[q] == ':') {
            ++q;
            while (q < text.size() && (text[q] == ' ' || text[q] == '\t' || text[q] == '\n')) ++q;
            char* end = nullptr;
            const double v = std::strtod(text.c_str() + q, &end);
            if (end != text.c_str() + q && std::isfinite(v)) out[key] = v;
            if (q < text.size() && text[q] == '"') {  // a string value: skip it whole
                const std::size_t vclose = text.find('"', q + 1);
                pos = vclose == std::string::npos ? text.size() : vclose + 1;
                continue;
            }
        }
        pos = close + 1;
    }
    return out;
}

/// The raw value text of "key" (its last occurrence, at any depth) in a JSON text written
/// by this program: a number, null, true/false, or a quoted string with its quotes; nothing
/// where the key does not occur.
inline std::optional<std::string> json_token(const std::string& text, const std::string& key) {
    const std::string pat = "\"" + key + "\":";
    const auto p = text.rfind(pat);
    if (p == std::string::npos) return std::nullopt;
    std::size_t b = p + pat.size();
    while (b < text.size() && (text[b] == ' ' || text[b] == '\t' || text[b] == '\n')) ++b;
    std::size_t e = b;
    if (e < text.size() && text[e] == '"') {
        const auto close = text.find('"', e + 1);
        e = close == std::string::npos ? text.size() : close + 1;
    } else {
        while (e < text.size() && text[e] != ',' && text[e] != '}' && text[e] != '\n' && text[e] != ' ') ++e;
    }
    return text.substr(b, e - b);
}

/// A JSON object sealed by the FNV-1a hash of its text: {..., "check": "<hash of the text before ', "check"'>"}.
inline std::string seal(const std::string& object) {
    const std::string body = object.substr(0, object.size() - 1);
    return body + ", \"check\": \"" + hex64(dem::fnv1a64(body.data(), body.size())) + "\"}\n";
}

/// The text of a sealed JSON object before its check, or nothing where the check is
/// missing or does not match (a damaged or incomplete file).
inline std::optional<std::string> sealed_body(const std::string& json) {
    const auto cp = json.rfind(", \"check\": \"");
    if (cp == std::string::npos || json.size() < cp + 30) return std::nullopt;
    std::string body = json.substr(0, cp);
    if (json.substr(cp) != ", \"check\": \"" + hex64(dem::fnv1a64(body.data(), body.size())) + "\"}\n") return std::nullopt;
    return body;
}

/// Whether a CSV text is the one a point's JSON body names (csv_fnv1a64) and not empty.
inline bool csv_matches(const std::string& body, const std::string& csv) {
    return !csv.empty() && json_string(body, "csv_fnv1a64") == hex64(dem::fnv1a64(csv.data(), csv.size()));
}

/// Why a study point's files are damaged, or nothing: a JSON that carries a check must
/// match it, and a CSV whose hash the JSON names must have that hash. (Files without a
/// check or a hash, written by hand or by other programs, are taken as they are.)
inline std::optional<std::string> point_damage(const std::string& json, const std::string& csv) {
    if (json.find(", \"check\": \"") != std::string::npos && !sealed_body(json))
        return std::string("its JSON does not match its check (damaged)");
    if (json_string(json, "csv_fnv1a64") && !csv_matches(json, csv))
        return std::string("its CSV does not match the hash its JSON names (damaged)");
    return std::nullopt;
}

}  // namespace grandis::cli
