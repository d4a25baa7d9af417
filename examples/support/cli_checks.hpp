// Command-line checks shared by the tools: CLI11's Range lets NaN through (every
// comparison with NaN is false), so a number option is checked to be finite as well.
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <string>

#include <stackpick/core/check.hpp>

namespace stackpick_tools {

/// A CLI11 validator: the value parses as a finite number in [lo, hi].
inline CLI::Validator finite_range(double lo, double hi) {
  const std::string range = stackpick::detail::range_text(lo, hi, false, false);
  return CLI::Validator(
      [lo, hi, range](std::string& s) -> std::string {
        double v = 0;
        std::size_t used = 0;
        try {
          v = std::stod(s, &used);
        } catch (const std::exception&) {
          return "'" + s + "' is not a number";
        }
        if (used != s.size()) return "'" + s + "' is not a number";
        if (!std::isfinite(v)) return "must be finite, got '" + s + "'";
        if (!(v >= lo && v <= hi)) return "must be in " + range + ", got " + s;
        return std::string();
      },
      "FINITE in " + range);
}

}  // namespace stackpick_tools
