#pragma once
// The JSON text of the study (study/): the writer of its one-line objects (json_object,
// the format of a point's JSON, a report's fits.json and the grandis program's --json
// output), the readers of the values in such a text (json_string, json_numbers, with
// nlohmann-json), the strict reader of a text given by hand (json_members, which names the
// key of a value that is not JSON where a parser's error gives only a position), and
// the number format of the messages (format_value). The seal of a point's JSON is in
// point_file.hpp.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iomanip>
#include <sstream>
#include <filesystem>
#include <iterator>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace grandis::study {

/// A number as the study's messages and the grandis program's show it: 10 significant digits.
[[nodiscard]] inline std::string format_value(double v) {
    std::ostringstream os;
    os << std::setprecision(10) << v;
    return os.str();
}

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

/// A JSON object's text, or the body of a sealed one (the text before its ', "check"',
/// which lacks the closing brace), parsed in the order written; nothing where it is not
/// one JSON object.
inline std::optional<nlohmann::ordered_json> parse_object(const std::string& text) {
    auto j = nlohmann::ordered_json::parse(text, nullptr, false);
    if (j.is_discarded()) j = nlohmann::ordered_json::parse(text + "}", nullptr, false);
    if (j.is_discarded() || !j.is_object()) return std::nullopt;
    return j;
}

/// The string value of the top-level "key" of a JSON object's text (or a sealed body),
/// or nothing where the key is missing, its value is not a string, or the text is not JSON.
inline std::optional<std::string> json_string(const std::string& json, const std::string& key) {
    const auto j = parse_object(json);
    if (!j) return std::nullopt;
    const auto it = j->find(key);
    if (it == j->end() || !it->is_string()) return std::nullopt;
    return it->get<std::string>();
}

/// Every key of a JSON object's text (or a sealed body), at any depth, whose value is a
/// finite number; null, strings, booleans, arrays and objects are skipped (an object's
/// members are visited). A key that occurs twice keeps its last number in the order
/// written. Empty where the text is not JSON.
inline std::map<std::string, double> json_numbers(const std::string& text) {
    std::map<std::string, double> out;
    const auto j = parse_object(text);
    if (!j) return out;
    std::function<void(const nlohmann::ordered_json&)> visit = [&](const nlohmann::ordered_json& object) {
        for (const auto& [key, value] : object.items()) {
            if (value.is_number()) {
                const double v = value.get<double>();
                if (std::isfinite(v)) out[key] = v;
            } else if (value.is_object()) {
                visit(value);
            }
        }
    };
    visit(*j);
    return out;
}

/// One member of an object in a JSON text: its key, its value's text and whether that
/// text is a JSON value (false for a bare word such as NaN, inf or 0x10).
struct json_member {
    std::string key;    ///< the key, its escapes decoded
    std::string token;  ///< the value as written: a number, null, true, false, "a string" with its quotes, or {...} / [...]
    bool number{false}; ///< the value is a JSON number (RFC 8259: no hex, no leading +, no NaN or inf)
    bool valid{true};   ///< the value is a JSON value (a bare word that is not one is kept as written)
    int depth{0};       ///< 0 for the members of the outermost object
};

/// Every member of every object of a JSON text holding one object, in the order written,
/// read strictly (RFC 8259): a key that occurs twice in one object, a text that is not one
/// whole object (truncated, or with more after it), a string with a raw control character
/// or a bad escape, throw std::runtime_error saying what and where. A bare word where a
/// value belongs (NaN, inf, 0x10, +1) is kept with valid = false, for the caller to refuse
/// naming the key.
inline std::vector<json_member> json_members(const std::string& text) {
    std::vector<json_member> out;
    std::size_t i = 0;
    auto fail = [&](const std::string& why) {
        std::string m = why;
        m += " (at character ";
        m += std::to_string(i + 1);
        m += ')';
        throw std::runtime_error(m);
    };
    auto space = [&] {
        while (i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '\n' || text[i] == '\r')) ++i;
    };
    auto hex = [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'); };
    // a string at text[i] == '"': its decoded text; i past the closing quote
    auto string = [&]() -> std::string {
        std::string s;
        ++i;
        for (;;) {
            if (i >= text.size()) fail("a string is not closed");
            const char c = text[i];
            if (c == '"') { ++i; return s; }
            if (static_cast<unsigned char>(c) < 0x20) fail("a control character inside a string");
            if (c != '\\') { s += c; ++i; continue; }
            if (i + 1 >= text.size()) fail("a string is not closed");
            const char e = text[i + 1];
            i += 2;
            switch (e) {
            case '"': s += '"'; break;
            case '\\': s += '\\'; break;
            case '/': s += '/'; break;
            case 'b': s += '\b'; break;
            case 'f': s += '\f'; break;
            case 'n': s += '\n'; break;
            case 'r': s += '\r'; break;
            case 't': s += '\t'; break;
            case 'u': {
                if (i + 4 > text.size() || !hex(text[i]) || !hex(text[i + 1]) || !hex(text[i + 2]) || !hex(text[i + 3]))
                    fail("a \\u escape without four hex digits");
                const unsigned u = static_cast<unsigned>(std::stoul(text.substr(i, 4), nullptr, 16));
                i += 4;
                if (u < 0x80) {
                    s += static_cast<char>(u);
                } else if (u < 0x800) {
                    s += static_cast<char>(0xC0 | (u >> 6));
                    s += static_cast<char>(0x80 | (u & 0x3F));
                } else {
                    s += static_cast<char>(0xE0 | (u >> 12));
                    s += static_cast<char>(0x80 | ((u >> 6) & 0x3F));
                    s += static_cast<char>(0x80 | (u & 0x3F));
                }
                break;
            }
            default: fail(std::string("a bad escape \\") + e + " in a string");
            }
        }
    };
    // whether text[b, e) is a JSON number
    auto is_number = [&](std::size_t b, std::size_t e) {
        auto digit = [&](std::size_t k) { return k < e && text[k] >= '0' && text[k] <= '9'; };
        std::size_t k = b;
        if (k < e && text[k] == '-') ++k;
        if (!digit(k)) return false;
        if (text[k] == '0') ++k;
        else while (digit(k)) ++k;
        if (k < e && text[k] == '.') {
            ++k;
            if (!digit(k)) return false;
            while (digit(k)) ++k;
        }
        if (k < e && (text[k] == 'e' || text[k] == 'E')) {
            ++k;
            if (k < e && (text[k] == '+' || text[k] == '-')) ++k;
            if (!digit(k)) return false;
            while (digit(k)) ++k;
        }
        return k == e;
    };
    // a value at text[i]; fills m's token, number and valid when m is given
    std::function<void(int, json_member*)> value = [&](int depth, json_member* m) {
        if (depth > 200) fail("objects or arrays nested more than 200 deep");
        space();
        if (i >= text.size()) fail("a value is missing (the text ends)");
        const std::size_t b = i;
        const char c = text[i];
        if (c == '{' || c == '[') {
            const bool object = c == '{';
            const char close = object ? '}' : ']';
            ++i;
            space();
            std::vector<std::string> keys;
            if (i < text.size() && text[i] == close) {
                ++i;
            } else {
                for (;;) {
                    space();
                    if (object) {
                        if (i >= text.size() || text[i] != '"') fail("a key (a quoted string) is missing");
                        json_member member;
                        member.key = string();
                        member.depth = depth;
                        for (const auto& k : keys)
                            if (k == member.key) fail("the key \"" + member.key + "\" occurs twice in one object");
                        keys.push_back(member.key);
                        space();
                        if (i >= text.size() || text[i] != ':') fail("a ':' is missing after the key \"" + member.key + "\"");
                        ++i;
                        const std::size_t at = out.size();
                        out.push_back(member);
                        json_member filled = member;
                        value(depth + 1, &filled);
                        out[at] = filled;
                    } else {
                        value(depth + 1, nullptr);
                    }
                    space();
                    if (i < text.size() && text[i] == ',') { ++i; continue; }
                    if (i < text.size() && text[i] == close) { ++i; break; }
                    fail(std::string("a ',' or '") + close + "' is missing");
                }
            }
        } else if (c == '"') {
            (void)string();
        } else {
            while (i < text.size() && std::string_view(",:{}[]\" \t\r\n").find(text[i]) == std::string_view::npos) ++i;
            if (i == b) fail(std::string("a value is missing before '") + c + "'");
            const std::string word = text.substr(b, i - b);
            const bool number = is_number(b, i);
            if (m) {
                m->number = number;
                m->valid = number || word == "true" || word == "false" || word == "null";
            }
        }
        if (m) m->token = text.substr(b, i - b);
    };
    space();
    if (i >= text.size() || text[i] != '{') fail("the text is not a JSON object");
    value(0, nullptr);
    space();
    if (i != text.size()) fail("more text after the object");
    return out;
}

/// A JSON object written one member at a time, keys in insertion order, on one line
/// ({"key": value, ...}); each value is serialised by nlohmann-json: a number as the
/// shortest text that reads back to the same double (0.03, not 0.029999999999999999; an
/// integral double as 2.0), a non-finite one as null, a string escaped as JSON requires.
class json_object {
public:
    /// A number: the shortest text that reads back to it; null where it is not finite.
    json_object& add(const std::string& key, double v) {
        return raw(key, std::isfinite(v) ? nlohmann::json(v).dump() : std::string("null"));
    }
    /// A list of numbers (each as add(double) writes it).
    json_object& add(const std::string& key, const std::vector<double>& values) {
        std::string list = "[";
        for (std::size_t k = 0; k < values.size(); ++k) {
            if (k) list += ", ";
            list += std::isfinite(values[k]) ? nlohmann::json(values[k]).dump() : std::string("null");
        }
        return raw(key, list + "]");
    }
    /// An integer.
    json_object& add(const std::string& key, long long v) { return raw(key, std::to_string(v)); }
    /// An integer.
    json_object& add(const std::string& key, int v) { return raw(key, std::to_string(v)); }
    /// An integer in [0, 2^64 - 1].
    json_object& add(const std::string& key, std::uint64_t v) { return raw(key, std::to_string(v)); }
    /// true or false.
    json_object& add(const std::string& key, bool v) { return raw(key, v ? "true" : "false"); }
    /// A string, escaped as JSON requires.
    json_object& add(const std::string& key, const std::string& v) { return raw(key, quote(v)); }
    /// A string, escaped as JSON requires.
    json_object& add(const std::string& key, const char* v) { return raw(key, quote(v)); }
    /// An object, nested.
    json_object& add(const std::string& key, const json_object& v) { return raw(key, v.str()); }
    /// A value given as JSON text, written as it is.
    json_object& raw(const std::string& key, const std::string& json) {
        items_.emplace_back(quote(key), json);
        return *this;
    }
    /// The object on one line: {"key": value, ...}, keys in the order added.
    [[nodiscard]] std::string str() const {
        std::string out = "{";
        for (std::size_t i = 0; i < items_.size(); ++i) {
            if (i) out += ", ";
            out += items_[i].first + ": " + items_[i].second;
        }
        return out + "}";
    }
    /// A string as JSON text (bytes that are not UTF-8 become U+FFFD).
    static std::string quote(std::string_view s) {
        return nlohmann::json(std::string(s)).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    }

private:
    std::vector<std::pair<std::string, std::string>> items_;
};

}  // namespace grandis::study
