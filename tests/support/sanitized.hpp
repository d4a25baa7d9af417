// Whether this test build runs under AddressSanitizer (5-10x slower), so big loops can
// scale down. GCC says so with __SANITIZE_ADDRESS__, clang 14 only through
// __has_feature; tests/CMakeLists.txt also defines STACKPICK_TEST_SANITIZED for any
// STACKPICK_SANITIZE build.
#pragma once

#if !defined(STACKPICK_TEST_SANITIZED)
#if defined(__SANITIZE_ADDRESS__)
#define STACKPICK_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define STACKPICK_TEST_SANITIZED 1
#endif
#endif
#endif

namespace stackpick::test {

#if defined(STACKPICK_TEST_SANITIZED)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

/// Divide a property test's case count by this: 10 under the sanitizers, else 1.
inline constexpr int kSanitizedScale = kSanitized ? 10 : 1;

}  // namespace stackpick::test
