/**
 * @file
 * @brief Precondition checks for parameter structs and public arguments: finite,
 * positive, non-negative, within a range, with one message wording across the library.
 *
 * Each check throws stackpick::InvalidArgument naming the argument, from a cold,
 * out-of-line helper, so a passing check costs one predictable branch. The argument
 * name is a `const char*` (a literal at almost every call site) or a `std::string`
 * (a name built at run time, e.g. "camera.yaml: fx"). Configuration-time only: the
 * real-time paths report a status instead.
 */
#pragma once

#include <cmath>
#include <string>
#include <type_traits>

#include "stackpick/core/error.hpp"

namespace stackpick {
namespace detail {

/// Cold throw for a name built at run time.
[[noreturn]]
#if defined(__GNUC__) || defined(__clang__)
__attribute__((noinline, cold))
#endif
inline void
throw_invalid_argument(const std::string& argument, const std::string& reason) {
  throw InvalidArgument(argument, reason);
}

/// "[lo, hi]" with the shortest exact decimal of each bound.
template <typename T>
std::string range_text(T lo, T hi, bool lo_open, bool hi_open) {
  auto num = [](T v) {
    if constexpr (std::is_floating_point_v<T>) {
      std::string s = std::to_string(static_cast<double>(v));
      // to_string prints 6 decimals; drop the trailing zeros ("0.500000" -> "0.5").
      if (s.find('.') != std::string::npos) {
        while (!s.empty() && s.back() == '0') s.pop_back();
        if (!s.empty() && s.back() == '.') s.pop_back();
      }
      return s;
    } else {
      return std::to_string(v);
    }
  };
  return std::string(lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + (hi_open ? ")" : "]");
}

}  // namespace detail

/// @brief Throws unless @p x is finite (not NaN, not ±inf).
/// @throws InvalidArgument "<name>: must be finite"
template <typename T, typename Name>
void check_finite(T x, const Name& name) {
  if (!std::isfinite(x)) detail::throw_invalid_argument(name, "must be finite");
}

/// @brief Throws unless @p x is finite and > 0.
/// @throws InvalidArgument "<name>: must be finite and > 0"
template <typename T, typename Name>
void check_positive(T x, const Name& name) {
  if (!(std::isfinite(x) && x > T(0))) detail::throw_invalid_argument(name, "must be finite and > 0");
}

/// @brief Throws unless @p x is finite and ≥ 0.
/// @throws InvalidArgument "<name>: must be finite and >= 0"
template <typename T, typename Name>
void check_non_negative(T x, const Name& name) {
  if (!(std::isfinite(x) && x >= T(0))) detail::throw_invalid_argument(name, "must be finite and >= 0");
}

/// @brief Throws unless lo ≤ @p x ≤ hi (NaN fails). For integers and floating point.
/// @throws InvalidArgument "<name>: must be in [lo, hi]"
template <typename T, typename Name>
void check_in_range(T x, T lo, T hi, const Name& name) {
  if (!(x >= lo && x <= hi))
    detail::throw_invalid_argument(name, "must be in " + detail::range_text(lo, hi, false, false));
}

/// @brief Throws unless lo < @p x ≤ hi (NaN fails): a range open at its lower end, such
/// as a duration or a scale in (0, 1].
/// @throws InvalidArgument "<name>: must be in (lo, hi]"
template <typename T, typename Name>
void check_in_range_open_low(T x, T lo, T hi, const Name& name) {
  if (!(x > lo && x <= hi))
    detail::throw_invalid_argument(name, "must be in " + detail::range_text(lo, hi, true, false));
}

}  // namespace stackpick
