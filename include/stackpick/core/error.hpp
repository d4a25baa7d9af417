/**
 * @file
 * @brief The library's exception type and its precondition checks.
 *
 * A violated precondition at a public, configuration-time boundary throws
 * stackpick::InvalidArgument with a message that names the offending argument.
 * Real-time paths (the servo step, per-frame detection) never throw: they report bad
 * data through a status value. STACKPICK_ASSERT is for internal invariants only and
 * compiles out under NDEBUG.
 */
#pragma once

#include <cassert>
#include <stdexcept>
#include <string>

namespace stackpick {

/**
 * @brief Thrown when a public function is given an argument that violates its
 * documented precondition (non-finite numbers, a non-rigid transform, a zero duration...).
 *
 * what() reads "<argument>: <reason>", so a log line tells which input to fix.
 * argument() returns the argument's name alone, for programs that map it to a field.
 */
class InvalidArgument : public std::invalid_argument {
 public:
  /// @param[in] argument name of the offending argument (or "file: field")
  /// @param[in] reason   what is wrong with it
  InvalidArgument(const std::string& argument, const std::string& reason)
      : std::invalid_argument(argument + ": " + reason), argument_(argument) {}

  /// The name of the argument that was rejected.
  const std::string& argument() const noexcept { return argument_; }

 private:
  std::string argument_;
};

namespace detail {

/// Cold, out-of-line throw so that the checks cost one predictable branch inline.
[[noreturn]]
#if defined(__GNUC__) || defined(__clang__)
__attribute__((noinline, cold))
#endif
inline void
throw_invalid_argument(const char* argument, const std::string& reason) {
  throw InvalidArgument(argument, reason);
}

}  // namespace detail
}  // namespace stackpick

/// Throws stackpick::InvalidArgument(argument, reason) unless @p condition holds.
/// Always active (also under NDEBUG): it guards the public boundary.
#define STACKPICK_CHECK(condition, argument, reason)                                     \
  do {                                                                                   \
    if (!(condition)) ::stackpick::detail::throw_invalid_argument((argument), (reason)); \
  } while (false)

/// Internal invariant; compiled out under NDEBUG. Never used for user input.
#define STACKPICK_ASSERT(condition) assert(condition)
