// Safe outputs for the command-line tools (stackpick-detect, stackpick-render,
// stackpick-cell-sim): every file is written completely or not at all, a failed write is
// an error naming the file, and a failed run leaves an existing output as it was.
//
// - write_file_atomically(path, bytes): "<path>.partial-<pid>" renamed over path.
// - OutputDir: a folder written as a whole. Files go to a staging folder beside it
//   (".<name>.partial-<pid>", same file system); commit() swaps it in, so the folder
//   holds only this run's files. A folder that is not empty and was not written by a
//   stackpick tool (no .stackpick-output marker) is refused unless force is set.
//
// Writes beyond RLIMIT_FSIZE (`ulimit -f`) must fail with EFBIG instead of killing the
// process with SIGXFSZ, so the tools call ignore_file_size_signal() first.
#pragma once

#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

#include <unistd.h>

namespace stackpick_tools {

/// An output that cannot be written: "<file>: <reason>", exit code 2 (detect, render) or
/// as the tool documents.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A write past `ulimit -f` returns EFBIG (reported) instead of raising SIGXFSZ.
inline void ignore_file_size_signal() {
#ifdef SIGXFSZ
  std::signal(SIGXFSZ, SIG_IGN);
#endif
}

namespace detail {
inline std::string errno_text(int e) { return e ? std::strerror(e) : "short write"; }

/// Writes @p bytes to @p path (which is created or truncated); true when all of it
/// reached the file system. @p err gets errno.
inline bool write_all(const std::string& path, const void* bytes, std::size_t size, int& err) {
  errno = 0;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    err = errno;
    return false;
  }
  const bool written = std::fwrite(bytes, 1, size, f) == size && std::fflush(f) == 0;
  err = written ? 0 : errno;
  const bool closed = std::fclose(f) == 0;
  if (written && !closed) err = errno;
  return written && closed;
}
}  // namespace detail

/// Writes @p bytes to "<path>.partial-<pid>" and renames it over @p path.
/// @throws OutputError "<path>: cannot be written (<reason>)"; an existing @p path is unchanged.
inline void write_file_atomically(const std::string& path, const std::string& bytes) {
  ignore_file_size_signal();
  const std::string tmp = path + ".partial-" + std::to_string(static_cast<long long>(::getpid()));
  int err = 0;
  if (!detail::write_all(tmp, bytes.data(), bytes.size(), err) ||
      std::rename(tmp.c_str(), path.c_str()) != 0) {
    if (err == 0) err = errno;
    std::remove(tmp.c_str());
    throw OutputError(path + ": cannot be written (" + detail::errno_text(err) + ")");
  }
}

/// A folder written as a whole (see the file comment).
class OutputDir {
 public:
  /// Marker file naming the tool that wrote a folder.
  static constexpr const char* kMarker = ".stackpick-output";

  /// @param final_path the folder the user asked for
  /// @param tool the tool's name, written to the marker
  /// @param force replace a non-empty folder not written by a stackpick tool
  /// @throws OutputError naming the folder: a file of that name, a foreign non-empty
  ///         folder without force, a parent that cannot be written
  OutputDir(const std::string& final_path, const std::string& tool, bool force) : tool_(tool) {
    namespace fs = std::filesystem;
    ignore_file_size_signal();
    std::error_code ec;
    fs::path p = fs::absolute(fs::path(final_path), ec).lexically_normal();
    if (ec) throw OutputError(final_path + ": cannot resolve the path (" + ec.message() + ")");
    if (!p.has_filename()) p = p.parent_path();  // "out/" -> "out"
    const std::string name = p.filename().string();
    if (name.empty() || name == "." || name == ".." || p == p.root_path())
      throw OutputError(final_path + ": give a folder of its own (it is replaced as a whole)");
    shown_ = final_path;
    final_ = p;
    if (fs::exists(p, ec)) {
      if (!fs::is_directory(p, ec)) throw OutputError(final_path + ": exists and is not a folder");
      if (::access(p.c_str(), W_OK) != 0) throw OutputError(final_path + ": the folder cannot be written");
      const bool ours = fs::exists(p / kMarker, ec);
      if (!ours && !fs::is_empty(p, ec) && !force)
        throw OutputError(
            final_path +
            ": exists, is not empty and was not written by a stackpick tool; choose another folder or "
            "give --force to replace it");
    }
    const fs::path parent = p.parent_path();
    if (!fs::is_directory(parent, ec)) {
      fs::create_directories(parent, ec);
      if (ec) throw OutputError(final_path + ": cannot create the parent folder (" + ec.message() + ")");
    }
    const std::string pid = std::to_string(static_cast<long long>(::getpid()));
    staging_ = parent / ("." + name + ".partial-" + pid);
    old_ = parent / ("." + name + ".old-" + pid);
    fs::remove_all(staging_, ec);
    if (!fs::create_directory(staging_, ec) || ec)
      throw OutputError(final_path + ": cannot be written (" +
                        (ec ? ec.message() : "cannot create a folder beside it") + ")");
  }
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  ~OutputDir() {
    std::error_code ec;
    if (!committed_) std::filesystem::remove_all(staging_, ec);
  }

  /// The name of @p rel in the final folder, for messages ("out/report.md").
  std::string shown(const std::string& rel) const { return (std::filesystem::path(shown_) / rel).string(); }
  /// Where @p rel is written before commit() (for writers that take a path).
  std::string staging_path(const std::string& rel) const { return (staging_ / rel).string(); }

  /// Creates the sub-folder @p rel. @throws OutputError naming it.
  void make_dir(const std::string& rel) const {
    std::error_code ec;
    std::filesystem::create_directories(staging_ / rel, ec);
    if (ec) throw OutputError(shown(rel) + ": cannot create the folder (" + ec.message() + ")");
  }

  /// Writes @p size bytes to @p rel. @throws OutputError "<folder>/<rel>: cannot be written (...)".
  void write(const std::string& rel, const void* bytes, std::size_t size) const {
    int err = 0;
    if (!detail::write_all(staging_path(rel), bytes, size, err))
      throw OutputError(shown(rel) + ": cannot be written (" + detail::errno_text(err) + ")");
  }
  /// Writes the string @p text to @p rel. @throws OutputError
  void write(const std::string& rel, const std::string& text) const { write(rel, text.data(), text.size()); }

  /// Replaces the final folder by the staged one. @throws OutputError (the final folder
  /// is then as it was).
  void commit() {
    namespace fs = std::filesystem;
    write(kMarker, tool_ + "\n");
    std::error_code ec;
    const bool had = fs::exists(final_, ec);
    fs::remove_all(old_, ec);
    if (had && std::rename(final_.c_str(), old_.c_str()) != 0)
      throw OutputError(shown_ + ": cannot be replaced (" + detail::errno_text(errno) + ")");
    if (std::rename(staging_.c_str(), final_.c_str()) != 0) {
      const int e = errno;
      if (had) (void)std::rename(old_.c_str(), final_.c_str());
      throw OutputError(shown_ + ": cannot be replaced (" + detail::errno_text(e) + ")");
    }
    committed_ = true;
    if (had) fs::remove_all(old_, ec);
  }

 private:
  std::string tool_, shown_;
  std::filesystem::path final_, staging_, old_;
  bool committed_ = false;
};

}  // namespace stackpick_tools
