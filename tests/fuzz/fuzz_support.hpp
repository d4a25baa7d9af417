// Shared helpers of the stackpick libFuzzer targets: a private scratch folder (in
// /dev/shm when there is one, so the loaders that take a path cost no disk I/O) that is
// removed at exit, and a byte reader that never runs out.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace stackpick_fuzz {

/// Stops the fuzzer with a message: a broken property is a finding, like a crash.
[[noreturn]] inline void fail(const char* what) {
  std::fprintf(stderr, "stackpick fuzz property violated: %s\n", what);
  std::abort();
}

#define STACKPICK_FUZZ_REQUIRE(cond)            \
  do {                                          \
    if (!(cond)) ::stackpick_fuzz::fail(#cond); \
  } while (false)

class Scratch {
 public:
  Scratch() {
    const char* base = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
    std::string templ = std::string(base) + "/stackpick_fuzz_XXXXXX";
    if (!mkdtemp(templ.data())) fail("cannot create the scratch folder");
    dir_ = templ;
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

  const std::string& dir() const { return dir_; }
  std::string path(const std::string& name) const { return dir_ + "/" + name; }

  /// Writes @p size bytes to <dir>/<name> and returns the path.
  std::string write(const std::string& name, const std::uint8_t* data, std::size_t size) const {
    const std::string p = path(name);
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!out) fail("cannot write a scratch file");
    return p;
  }
  std::string write(const std::string& name, const std::string& text) const {
    return write(name, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  }

 private:
  std::string dir_;
};

inline Scratch& scratch() {
  static Scratch s;
  return s;
}

/// Reads the fuzzer's bytes in order; past the end it starts over (so a short input
/// still fills a whole image), and an empty input reads zeros.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : d_(data), n_(size) {}
  std::uint8_t u8() {
    if (n_ == 0) return 0;
    const std::uint8_t v = d_[i_ % n_];
    ++i_;
    return v;
  }
  std::uint16_t u16() {
    const auto lo = u8();
    const auto hi = u8();
    return static_cast<std::uint16_t>(lo | (hi << 8));
  }
  /// Copies the next `count` bytes (cyclically) to `dst`: an image row in a few memcpy
  /// calls instead of a call per byte, which dominated the detection targets' time.
  void fill(void* dst, std::size_t count) {
    auto* out = static_cast<std::uint8_t*>(dst);
    if (n_ == 0) {
      std::memset(out, 0, count);
      i_ += count;
      return;
    }
    while (count > 0) {
      const std::size_t at = i_ % n_;
      const std::size_t k = std::min(count, n_ - at);
      std::memcpy(out, d_ + at, k);
      out += k;
      i_ += k;
      count -= k;
    }
  }
  std::size_t consumed() const { return i_; }

 private:
  const std::uint8_t* d_;
  std::size_t n_;
  std::size_t i_ = 0;
};

}  // namespace stackpick_fuzz
