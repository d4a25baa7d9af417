/**
 * @file
 * @brief Table-driven reading of a parsed document (io/document.hpp) into a parameter
 * struct: each key maps to a member with its type, its range and its unit; unknown keys,
 * wrong types, out-of-range values and integers that do not fit are errors naming the
 * file and the key ("<file>: <section.key>: must be in [1, 120] Hz (line 4: got 1e9)").
 *
 * The camera file (vision/camera_file.hpp), stackpick-detect's --params and
 * stackpick-cell-sim's --config are read through this one reader.
 */
#pragma once

#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "stackpick/core/check.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/io/document.hpp"

namespace stackpick {
namespace io {

/// @brief Why a scalar is not the number asked for.
enum class NumberStatus {
  Ok,          ///< parsed exactly (a real may have rounded, or underflowed to a subnormal or 0)
  NotANumber,  ///< not written as a number (quoted, a word, trailing text, hex, "nan")
  Overflow,    ///< an integer beyond ±9.2e18 (a real beyond ±1.8e308 reads as ±inf)
};

/**
 * @brief Reads a decimal integer: optional sign, digits only.
 * @param[in] text the scalar's text
 * @param[out] out the value when the status is Ok
 * @return Ok, NotANumber or Overflow (never a wrapped value)
 */
inline NumberStatus parse_integer(std::string_view text, long long& out) {
  std::size_t i = 0;
  bool neg = false;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) neg = text[i++] == '-';
  if (i == text.size()) return NumberStatus::NotANumber;
  unsigned long long v = 0;
  const unsigned long long limit = neg ? 9223372036854775808ULL : 9223372036854775807ULL;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (c < '0' || c > '9') return NumberStatus::NotANumber;
    const unsigned d = static_cast<unsigned>(c - '0');
    if (v > (limit - d) / 10) return NumberStatus::Overflow;
    v = v * 10 + d;
  }
  out =
      neg ? (v == 9223372036854775808ULL ? std::numeric_limits<long long>::min() : -static_cast<long long>(v))
          : static_cast<long long>(v);
  return NumberStatus::Ok;
}

/**
 * @brief Reads a decimal real: `[+-]digits[.digits][e[+-]digits]` (a leading or trailing
 * '.' allowed, as OpenCV writes "0."), or YAML's `.inf`, `-.inf`, `.nan` in any case.
 * Underflow gives the subnormal or zero (1e-320 is a number); overflow gives ±inf.
 * @param[in] text the scalar's text
 * @param[out] out the value when the status is Ok
 * @return Ok or NotANumber
 */
inline NumberStatus parse_real(std::string_view text, double& out) {
  std::string lower;
  for (const char c : text) lower += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  if (lower == ".inf" || lower == "+.inf")
    return out = std::numeric_limits<double>::infinity(), NumberStatus::Ok;
  if (lower == "-.inf") return out = -std::numeric_limits<double>::infinity(), NumberStatus::Ok;
  if (lower == ".nan") return out = std::numeric_limits<double>::quiet_NaN(), NumberStatus::Ok;
  std::size_t i = 0, digits = 0;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
  while (i < text.size() && text[i] >= '0' && text[i] <= '9') ++i, ++digits;
  if (i < text.size() && text[i] == '.') {
    ++i;
    while (i < text.size() && text[i] >= '0' && text[i] <= '9') ++i, ++digits;
  }
  if (digits == 0) return NumberStatus::NotANumber;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
    std::size_t e = 0;
    while (i < text.size() && text[i] >= '0' && text[i] <= '9') ++i, ++e;
    if (e == 0) return NumberStatus::NotANumber;
  }
  if (i != text.size()) return NumberStatus::NotANumber;
  const std::string s(text);
  errno = 0;
  out = std::strtod(s.c_str(), nullptr);  // the grammar above is a subset of strtod's
  return NumberStatus::Ok;
}

/// @brief The text of @p n for a message: at most 40 characters.
inline std::string shown(const Node& n) {
  std::string t = n.kind == Node::Kind::Scalar ? n.text : std::string(n.kind_name());
  if (t.size() > 40) t = t.substr(0, 37) + "...";
  return t;
}

/// @brief Throws InvalidArgument "<file>: <key>" with "<why> (line N)".
/// @param[in] file the file name
/// @param[in] key the key
/// @param[in] at the node whose line is named (nullptr: no line)
/// @param[in] why the reason
[[noreturn]] inline void fail(const std::string& file, const std::string& key, const Node* at,
                              const std::string& why) {
  stackpick::detail::throw_invalid_argument(file + ": " + key,
                                            at ? why + " (line " + std::to_string(at->line) + ")" : why);
}

/// @brief A real number (@p n a plain scalar; @p file and @p key name it in messages).
/// @throws InvalidArgument "<file>: <key>: must be a number" / "must be finite"
inline double to_real(const Node& n, const std::string& file, const std::string& key) {
  double v = 0;
  if (n.kind != Node::Kind::Scalar || n.quoted || parse_real(n.text, v) != NumberStatus::Ok)
    fail(file, key, &n, "must be a number, got '" + shown(n) + "'");
  if (!std::isfinite(v)) fail(file, key, &n, "must be finite, got '" + shown(n) + "'");
  return v;
}

/// @brief An integer (@p n a plain scalar; @p file and @p key name it in messages).
/// @throws InvalidArgument "<file>: <key>: must be an integer" / "... does not fit"
inline long long to_integer(const Node& n, const std::string& file, const std::string& key) {
  long long v = 0;
  const NumberStatus st =
      n.kind == Node::Kind::Scalar && !n.quoted ? parse_integer(n.text, v) : NumberStatus::NotANumber;
  if (st == NumberStatus::Overflow) fail(file, key, &n, "integer " + shown(n) + " does not fit in 64 bits");
  if (st != NumberStatus::Ok) fail(file, key, &n, "must be an integer, got '" + shown(n) + "'");
  return v;
}

/// @brief true/false (any case) or 1/0 (@p n a plain scalar; @p file, @p key for messages).
/// @throws InvalidArgument "<file>: <key>: must be true or false"
inline bool to_bool(const Node& n, const std::string& file, const std::string& key) {
  if (n.kind == Node::Kind::Scalar && !n.quoted) {
    std::string t;
    for (const char c : n.text) t += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    if (t == "true" || t == "1") return true;
    if (t == "false" || t == "0") return false;
  }
  fail(file, key, &n, "must be true or false, got '" + shown(n) + "'");
}

/// @brief A string scalar, quoted or plain (@p file, @p key for messages).
/// @throws InvalidArgument "<file>: <key>: must be a string"
inline std::string to_string_value(const Node& n, const std::string& file, const std::string& key) {
  if (n.kind != Node::Kind::Scalar)
    fail(file, key, &n, std::string("must be a string, got ") + n.kind_name());
  return n.text;
}

/// @brief Throws unless lo ≤ v ≤ hi: "must be in [lo, hi] <unit> (line N: got v)".
/// @param[in] v the value read
/// @param[in] lo lowest value accepted
/// @param[in] hi highest value accepted
/// @param[in] unit appended to the range ("m", "Hz"; "" for none)
/// @param[in] n the node (for the line)
/// @param[in] file the file name for the message
/// @param[in] key the key for the message
inline void check_range(double v, double lo, double hi, const char* unit, const Node& n,
                        const std::string& file, const std::string& key) {
  if (v >= lo && v <= hi) return;
  std::string range = stackpick::detail::range_text(lo, hi, false, false);
  if (unit && *unit) range += std::string(" ") + unit;
  fail(file, key, &n, "must be in " + range + ", got " + shown(n));
}

/// @brief One row of a key table: key -> member, type, range, unit.
/// @tparam S the parameter struct
template <typename S>
struct Field {
  /// A member read by hand (a list, a rectangle): gets the node, the struct and the
  /// "<file>", "<key>" names for messages.
  using Custom = void (*)(const Node& node, S& out, const std::string& file, const std::string& key);
  /// The member written.
  using Target = std::variant<double S::*, float S::*, int S::*, std::uint64_t S::*, bool S::*, Custom>;
  const char* key;        ///< the key in the file
  Target target;          ///< the member (or the Custom reader)
  double lo = 0;          ///< lowest accepted value (numbers)
  double hi = 0;          ///< highest accepted value (numbers)
  const char* unit = "";  ///< unit for messages and docs ("m", "s", "Hz", "px", "")
};

/**
 * @brief Reads the keys of the map @p node into @p out through @p table.
 * @param[in] node the map (an error names @p file and @p section when it is not a map)
 * @param[in,out] out the struct; keys absent from the file keep their values
 * @param[in] table the key table
 * @param[in] count entries in @p table
 * @param[in] file the file name for messages
 * @param[in] section "" for the top level, else the section's key ("hardware")
 * @param[in] ignored keys accepted and skipped (other tools' keys in a shared format),
 *            nullptr-terminated; may be nullptr
 * @throws InvalidArgument "<file>: <section.key>: <reason>" for an unknown key, a wrong
 *         type, a value out of range or an integer that does not fit
 */
template <typename S>
void read_fields(const Node& node, S& out, const Field<S>* table, std::size_t count, const std::string& file,
                 const std::string& section = "", const char* const* ignored = nullptr) {
  const std::string prefix = section.empty() ? "" : section + ".";
  if (node.kind != Node::Kind::Map)
    fail(file, section.empty() ? "top level" : section, &node,
         std::string("must be a map of 'key: value' lines, got ") + node.kind_name());
  for (std::size_t i = 0; i < node.keys.size(); ++i) {
    const std::string& k = node.keys[i];
    const Node& v = node.items[i];
    const std::string key = prefix + k;
    const Field<S>* f = nullptr;
    for (std::size_t j = 0; j < count; ++j)
      if (k == table[j].key) f = &table[j];
    if (!f) {
      bool skip = false;
      for (const char* const* g = ignored; g && *g; ++g) skip = skip || k == *g;
      if (skip) continue;
      std::string known;
      for (std::size_t j = 0; j < count && known.size() < 200; ++j)
        known += std::string(j ? ", " : "") + table[j].key;
      fail(file, key, &v, "unknown key (known: " + known + ")");
    }
    if (v.kind == Node::Kind::Null && !std::holds_alternative<typename Field<S>::Custom>(f->target))
      fail(file, key, &v, "has no value");
    std::visit(
        [&](auto member) {
          using M = decltype(member);
          if constexpr (std::is_same_v<M, typename Field<S>::Custom>) {
            member(v, out, file, key);
          } else if constexpr (std::is_same_v<M, bool S::*>) {
            out.*member = to_bool(v, file, key);
          } else if constexpr (std::is_same_v<M, double S::*> || std::is_same_v<M, float S::*>) {
            const double x = to_real(v, file, key);
            check_range(x, f->lo, f->hi, f->unit, v, file, key);
            using T = std::remove_reference_t<decltype(out.*member)>;
            out.*member = static_cast<T>(x);
          } else {
            const long long x = to_integer(v, file, key);
            check_range(static_cast<double>(x), f->lo, f->hi, f->unit, v, file, key);
            using T = std::remove_reference_t<decltype(out.*member)>;
            out.*member = static_cast<T>(x);
          }
        },
        f->target);
  }
}

/// @brief read_fields() for a table array.
/// @param[in] node the map
/// @param[in,out] out the struct
/// @param[in] table the key table
/// @param[in] file the file name for messages
/// @param[in] section "" or the section's key
/// @param[in] ignored keys skipped (nullptr-terminated) or nullptr
template <typename S, std::size_t N>
void read_fields(const Node& node, S& out, const Field<S> (&table)[N], const std::string& file,
                 const std::string& section = "", const char* const* ignored = nullptr) {
  read_fields(node, out, table, N, file, section, ignored);
}

/**
 * @brief A sequence of reals with a length and a per-entry range.
 * @param[in] n the node (a flow or block sequence)
 * @param[in] file the file name for messages
 * @param[in] key the key for messages
 * @param[in] min_count fewest entries
 * @param[in] max_count most entries
 * @param[in] lo lowest entry
 * @param[in] hi highest entry
 * @param[in] unit of the entries, for messages
 * @throws InvalidArgument "<file>: <key>[i]: ..." or "<file>: <key>: needs N to M numbers"
 */
inline std::vector<double> to_real_list(const Node& n, const std::string& file, const std::string& key,
                                        std::size_t min_count, std::size_t max_count, double lo, double hi,
                                        const char* unit) {
  if (n.kind == Node::Kind::Null && min_count == 0) return {};
  if (n.kind != Node::Kind::Sequence)
    fail(file, key, &n, std::string("must be a list [a, b, ...], got ") + n.kind_name());
  if (n.items.size() < min_count || n.items.size() > max_count)
    fail(file, key, &n,
         "needs " +
             (min_count == max_count ? std::to_string(min_count)
                                     : std::to_string(min_count) + " to " + std::to_string(max_count)) +
             " numbers, got " + std::to_string(n.items.size()));
  std::vector<double> v;
  for (std::size_t i = 0; i < n.items.size(); ++i) {
    const std::string k = key + "[" + std::to_string(i) + "]";
    v.push_back(to_real(n.items[i], file, k));
    check_range(v.back(), lo, hi, unit, n.items[i], file, k);
  }
  return v;
}

}  // namespace io
}  // namespace stackpick
