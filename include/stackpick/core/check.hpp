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
#include <cstdio>
#include <cstdlib>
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

/// The shortest decimal that reads back as @p v ("0.5", "2", "1e-09", "4294967295").
inline std::string number_text(double v) {
  char buf[32];
  if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 1e16) {  // integral: no exponent ("120")
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

/// "[lo, hi]" with the shortest exact decimal of each bound.
template <typename T>
std::string range_text(T lo, T hi, bool lo_open, bool hi_open) {
  auto num = [](T v) {
    if constexpr (std::is_floating_point_v<T>) {
      return number_text(static_cast<double>(v));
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
