/**
 * @file
 * @brief The one parser of stackpick's text files (camera files, detector parameters,
 * the cell configuration): the YAML subset those files use and JSON, into a plain tree,
 * with size, depth and node-count limits checked before anything is allocated or
 * recursed.
 *
 * Accepted (docs/errors.md "File readers"):
 * - JSON (a document starting with `{` or `[`), as OpenCV's FileStorage writes it;
 * - YAML block mappings and sequences (spaces only, no tabs in the indentation), flow
 *   collections `[...]` and `{...}` across lines, plain, 'single' and "double" quoted
 *   scalars, `#` comments, one `%YAML:1.0` / `%YAML 1.2` directive and one `---`
 *   document start (OpenCV's and ROS camera_info's files, with or without the
 *   directive), node tags such as `!!opencv-matrix` (kept on the node);
 * - refused with the line: anchors and aliases, block scalars (`|`, `>`), multi-line
 *   plain scalars, a second document, duplicate keys, empty keys, control characters.
 *
 * Why our own parser and not cv::FileStorage or yaml-cpp: OpenCV 4.6's YAML reader never
 * returns on some damaged files and recurses without a limit (100 000 nested `[` crash
 * it); yaml-cpp 0.7 is safe from both but would be a new dependency of the vision
 * component, and it reports its nesting limit as "bad file" at line 1, column 1. The
 * grammar above is linear in the input by construction (each character is looked at a
 * bounded number of times), recursion is bounded by ReadLimits::max_depth, and every
 * error names the file and the line.
 *
 * Nothing under include/ reads files except the file readers (this header,
 * io/config_reader.hpp and vision/camera_file.hpp, which use it).
 *
 * One header above the usual size: the tokenizer, the YAML-subset and JSON grammars and
 * the document tree share one set of limits and one error path, and are reviewed as one.
 */
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "stackpick/core/error.hpp"

namespace stackpick {
namespace io {

/// @brief Limits of read_document() / parse_document(): a file over them is refused
/// before it is parsed (size) or at the node that crosses them (depth, count).
struct ReadLimits {
  /// Largest file accepted, bytes (1 MiB: camera and parameter files are a few KiB).
  std::size_t max_bytes = std::size_t(1) << 20;
  /// Deepest nesting of collections (a camera file nests 3 levels).
  int max_depth = 32;
  /// Most nodes (scalars, maps, sequences) in one document.
  std::size_t max_nodes = std::size_t(1) << 17;
};

/// @brief A node of a parsed document: null, a scalar, a sequence or a map (keys in file
/// order, unique).
struct Node {
  /// What the node is.
  enum class Kind { Null, Scalar, Sequence, Map };
  Kind kind = Kind::Null;         ///< null: an empty value (`key:` with nothing after it)
  std::string text;               ///< a scalar's text, unquoted and unescaped
  bool quoted = false;            ///< the scalar was written in quotes: a string, never a number
  std::string tag;                ///< the node's tag without the leading `!!` / `!` ("" when none)
  int line = 0;                   ///< 1-based line where the node starts
  std::vector<Node> items;        ///< sequence items, or map values in file order
  std::vector<std::string> keys;  ///< map keys, one per entry of items

  /// @brief The value of @p key in a map, nullptr when absent (or not a map).
  /// @param[in] key the map key
  const Node* find(std::string_view key) const {
    if (kind != Kind::Map) return nullptr;
    for (std::size_t i = 0; i < keys.size(); ++i)
      if (keys[i] == key) return &items[i];
    return nullptr;
  }
  /// @brief "null", "a scalar", "a sequence" or "a map", for messages.
  const char* kind_name() const {
    switch (kind) {
      case Kind::Null: return "empty";
      case Kind::Scalar: return "a scalar";
      case Kind::Sequence: return "a sequence";
      case Kind::Map: return "a map";
    }
    return "?";
  }
};

namespace detail {

class DocumentParser {
 public:
  DocumentParser(std::string_view text, const std::string& name, const ReadLimits& limits)
      : s_(text), name_(name), lim_(limits) {}

  Node parse() {
    if (s_.size() > lim_.max_bytes) fail_file("larger than " + std::to_string(lim_.max_bytes) + " bytes");
    check_characters();
    if (s_.size() >= 3 && s_.substr(0, 3) == "\xEF\xBB\xBF") p_ = 3;  // UTF-8 byte order mark
    skip_blank_lines();
    if (p_ < s_.size() && (s_[p_] == '{' || s_[p_] == '[')) {  // JSON or a YAML flow document
      Node root = flow_value(0);
      skip_flow_space();
      if (p_ < s_.size()) fail_here("text after the end of the document");
      return root;
    }
    bool directive = false;
    while (p_ < s_.size() && s_[p_] == '%') {  // %YAML:1.0 (OpenCV), %YAML 1.2
      const std::string_view l = rest_of_line();
      if (directive) fail_here("more than one directive");
      if (l.substr(0, 5) != "%YAML") fail_here("unsupported directive (only %YAML)");
      directive = true;
      next_line();
      skip_blank_lines();
    }
    if (at_marker("---")) {
      p_ += 3;
      skip_inline_space();
      if (!at_line_end()) fail_here("content after '---' (write the document's keys on the next lines)");
      next_line();
      skip_blank_lines();
    } else if (directive) {
      fail_here("a %YAML directive must be followed by '---'");
    }
    Node root;
    root.line = line_;
    if (p_ < s_.size() && !at_marker("...") && !at_marker("---")) root = block_node(column(), 0);
    if (at_marker("...")) {
      p_ += 3;
      skip_inline_space();
      if (!at_line_end()) fail_here("content after '...'");
      next_line();
      skip_blank_lines();
    }
    if (p_ < s_.size()) {
      if (at_marker("---")) fail_here("a second document ('---'): a file holds one document");
      fail_here("unexpected text (check the indentation)");
    }
    return root;
  }

 private:
  std::string_view s_;
  const std::string& name_;
  ReadLimits lim_;
  std::size_t p_ = 0;
  std::size_t line_start_ = 0;
  int line_ = 1;
  std::size_t nodes_ = 0;

  [[noreturn]] void fail_file(const std::string& why) const { throw InvalidArgument(name_, why); }
  [[noreturn]] void fail_at(int line, const std::string& why) const {
    throw InvalidArgument(name_, "line " + std::to_string(line) + ": " + why);
  }
  [[noreturn]] void fail_here(const std::string& why) const { fail_at(line_, why); }

  void check_characters() {
    int line = 1;
    for (std::size_t i = 0; i < s_.size(); ++i) {
      const unsigned char c = static_cast<unsigned char>(s_[i]);
      if (c == '\n')
        ++line;
      else if ((c < 0x20 && c != '\t' && c != '\r') || c == 0x7F)
        fail_at(line, "control character " + std::to_string(int(c)) + " (not a text file)");
      else if (c == '\r' && !(i + 1 < s_.size() && s_[i + 1] == '\n'))
        fail_at(line, "a carriage return not followed by a line feed");
    }
  }

  Node& count(Node& n) {
    if (++nodes_ > lim_.max_nodes) fail_here("more than " + std::to_string(lim_.max_nodes) + " values");
    return n;
  }
  void check_depth(int depth) const {
    if (depth > lim_.max_depth) fail_here("nested deeper than " + std::to_string(lim_.max_depth) + " levels");
  }

  // ---- positions ---------------------------------------------------------------
  int column() const { return static_cast<int>(p_ - line_start_); }
  char at(std::size_t i) const { return i < s_.size() ? s_[i] : '\0'; }
  bool at_line_end() const {
    return p_ >= s_.size() || s_[p_] == '\n' || s_[p_] == '\r' || is_comment_start(p_);
  }
  bool is_comment_start(std::size_t i) const {
    return at(i) == '#' && (i == line_start_ || at(i - 1) == ' ' || at(i - 1) == '\t');
  }
  std::string_view rest_of_line() const {
    std::size_t e = p_;
    while (e < s_.size() && s_[e] != '\n') ++e;
    return s_.substr(p_, e - p_);
  }
  /// A document marker ("---" or "...") at the start of a line, followed by a blank or
  /// the end of the line.
  bool at_marker(const char* m) const {
    if (column() != 0 || s_.substr(p_, 3) != m) return false;
    const char c = at(p_ + 3);
    return c == '\0' || c == ' ' || c == '\t' || c == '\n' || c == '\r';
  }
  void skip_inline_space() {
    while (p_ < s_.size() && (s_[p_] == ' ' || s_[p_] == '\t')) ++p_;
  }
  /// Moves to the start of the next line (past the rest of this one).
  void next_line() {
    while (p_ < s_.size() && s_[p_] != '\n') ++p_;
    if (p_ < s_.size()) {
      ++p_;
      ++line_;
      line_start_ = p_;
    }
  }
  /// Skips empty and comment-only lines; leaves p_ at the first non-blank character of
  /// a content line (or the end). Tabs may not indent.
  void skip_blank_lines() {
    for (;;) {
      std::size_t q = p_;
      while (q < s_.size() && s_[q] == ' ') ++q;
      if (q < s_.size() && s_[q] == '\t') {
        std::size_t r = q;
        while (r < s_.size() && (s_[r] == ' ' || s_[r] == '\t')) ++r;
        if (!(r >= s_.size() || s_[r] == '\n' || s_[r] == '\r' || s_[r] == '#'))
          fail_here("a tab in the indentation (YAML indents with spaces)");
        q = r;
      }
      if (q >= s_.size()) {
        p_ = q;
        return;
      }
      if (s_[q] == '\n' || s_[q] == '\r' || s_[q] == '#') {
        p_ = q;
        next_line();
        continue;
      }
      p_ = q;
      return;
    }
  }
  /// Flow context: blanks, line breaks and comments between tokens.
  void skip_flow_space() {
    for (;;) {
      while (p_ < s_.size() && (s_[p_] == ' ' || s_[p_] == '\t' || s_[p_] == '\r')) ++p_;
      if (p_ < s_.size() && s_[p_] == '\n') {
        ++p_;
        ++line_;
        line_start_ = p_;
        continue;
      }
      if (p_ < s_.size() && is_comment_start(p_)) {
        while (p_ < s_.size() && s_[p_] != '\n') ++p_;
        continue;
      }
      return;
    }
  }

  // ---- scalars -----------------------------------------------------------------
  static void append_utf8(std::string& out, unsigned cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }
  /// A quoted scalar at p_ (on one line).
  std::string quoted_text() {
    const char q = s_[p_++];
    std::string out;
    for (;;) {
      if (p_ >= s_.size() || s_[p_] == '\n' || s_[p_] == '\r') fail_here("unterminated quoted string");
      const char c = s_[p_++];
      if (q == '\'' && c == '\'') {
        if (at(p_) == '\'') {
          out += '\'';
          ++p_;
          continue;
        }
        return out;
      }
      if (q == '"' && c == '"') return out;
      if (q == '"' && c == '\\') {
        const char e = at(p_++);
        switch (e) {
          case '"': out += '"'; break;
          case '\\': out += '\\'; break;
          case '/': out += '/'; break;
          case 'n': out += '\n'; break;
          case 't': out += '\t'; break;
          case 'r': out += '\r'; break;
          case 'b': out += '\b'; break;
          case 'f': out += '\f'; break;
          case 'u': {
            unsigned cp = 0;
            for (int i = 0; i < 4; ++i) {
              const char h = at(p_++);
              cp <<= 4;
              if (h >= '0' && h <= '9')
                cp |= unsigned(h - '0');
              else if (h >= 'a' && h <= 'f')
                cp |= unsigned(h - 'a' + 10);
              else if (h >= 'A' && h <= 'F')
                cp |= unsigned(h - 'A' + 10);
              else
                fail_here("bad \\u escape in a quoted string");
            }
            append_utf8(out, cp);
            break;
          }
          default: fail_here("unknown escape in a quoted string");
        }
        continue;
      }
      out += c;
    }
  }
  void refuse_unsupported(char c) const {
    if (c == '&' || c == '*') fail_here("anchors and aliases (&, *) are not supported");
    if (c == '|' || c == '>') fail_here("block scalars (|, >) are not supported");
    if (c == '@' || c == '`') fail_here("a plain value may not start with '@' or '`'");
  }
  /// An optional tag (`!!opencv-matrix`, `!name`) at p_; blanks after it skipped.
  std::string tag() {
    if (at(p_) != '!') return {};
    while (at(p_) == '!') ++p_;
    const std::size_t n0 = p_;
    while (p_ < s_.size() && s_[p_] != ' ' && s_[p_] != '\t' && s_[p_] != '\n' && s_[p_] != '\r' &&
           s_[p_] != ',' && s_[p_] != ']' && s_[p_] != '}' && s_[p_] != '[' && s_[p_] != '{')
      ++p_;
    if (p_ == n0) fail_here("an empty tag");
    std::string t(s_.substr(n0, p_ - n0));
    skip_inline_space();
    return t;
  }

  // ---- flow collections (JSON, [..], {..}) ---------------------------------------
  Node flow_value(int depth) {
    skip_flow_space();
    Node n;
    n.line = line_;
    n.tag = tag();
    skip_flow_space();
    const char c = at(p_);
    if (c == '[' || c == '{') {
      check_depth(depth + 1);
      const bool map = c == '{';
      n.kind = map ? Node::Kind::Map : Node::Kind::Sequence;
      count(n);
      ++p_;
      const char close = map ? '}' : ']';
      skip_flow_space();
      while (at(p_) != close) {
        if (p_ >= s_.size()) fail_at(n.line, std::string("unterminated '") + c + "'");
        if (map) {
          skip_flow_space();
          const int kline = line_;
          std::string key;
          if (at(p_) == '"' || at(p_) == '\'') {
            key = quoted_text();
          } else {
            const std::size_t b = p_;
            while (p_ < s_.size() && s_[p_] != ':' && s_[p_] != ',' && s_[p_] != '}' && s_[p_] != '\n' &&
                   s_[p_] != '[' && s_[p_] != ']' && s_[p_] != '{' && !is_comment_start(p_))
              ++p_;
            key = trim(s_.substr(b, p_ - b));
          }
          if (key.empty()) fail_at(kline, "an empty key");
          add_key(n, key, kline);
          skip_flow_space();
          if (at(p_) == ':') {
            ++p_;
            skip_flow_space();
            if (at(p_) == ',' || at(p_) == '}') {
              Node v;
              v.line = line_;
              n.items.push_back(std::move(count(v)));
            } else {
              n.items.push_back(flow_value(depth + 1));
            }
          } else {
            fail_at(kline, "expected ':' after the key '" + key + "'");
          }
        } else {
          if (at(p_) == ',') fail_here("an empty entry in a sequence");
          n.items.push_back(flow_value(depth + 1));
        }
        skip_flow_space();
        if (at(p_) == ',') {
          ++p_;
          skip_flow_space();
        } else if (at(p_) != close) {
          if (p_ >= s_.size()) fail_at(n.line, std::string("unterminated '") + c + "'");
          fail_here(std::string("expected ',' or '") + close + "'");
        }
      }
      ++p_;
      return n;
    }
    n.kind = Node::Kind::Scalar;
    count(n);
    if (c == '"' || c == '\'') {
      n.text = quoted_text();
      n.quoted = true;
      return n;
    }
    refuse_unsupported(c);
    const std::size_t b = p_;
    while (p_ < s_.size() && s_[p_] != ',' && s_[p_] != ']' && s_[p_] != '}' && s_[p_] != '\n' &&
           s_[p_] != '[' && s_[p_] != '{' && !is_comment_start(p_)) {
      if (s_[p_] == ':' && (at(p_ + 1) == ' ' || at(p_ + 1) == '\n' || at(p_ + 1) == ','))
        fail_here("a ': ' inside a flow value");
      ++p_;
    }
    n.text = trim(s_.substr(b, p_ - b));
    if (n.text.empty()) fail_here("a missing value");
    return n;
  }

  static std::string trim(std::string_view v) {
    std::size_t b = 0, e = v.size();
    while (b < e && (v[b] == ' ' || v[b] == '\t' || v[b] == '\r')) ++b;
    while (e > b && (v[e - 1] == ' ' || v[e - 1] == '\t' || v[e - 1] == '\r')) --e;
    return std::string(v.substr(b, e - b));
  }

  void add_key(Node& map, const std::string& key, int line) {
    for (const auto& k : map.keys)
      if (k == key) fail_at(line, "the key '" + key + "' appears twice");
    map.keys.push_back(key);
  }

  // ---- block structure -------------------------------------------------------------
  bool is_dash() const {
    return at(p_) == '-' &&
           (at(p_ + 1) == ' ' || at(p_ + 1) == '\n' || at(p_ + 1) == '\r' || at(p_ + 1) == '\0');
  }
  /// The content line at p_ starts a block node whose entries are at column @p col.
  Node block_node(int col, int depth) {
    check_depth(depth + 1);
    if (at(p_) == '-' &&
        (at(p_ + 1) == ' ' || at(p_ + 1) == '\n' || at(p_ + 1) == '\r' || at(p_ + 1) == '\0'))
      return block_sequence(col, depth + 1);
    return block_map(col, depth + 1);
  }

  /// After the content of an entry: the rest of the line must be blank or a comment.
  void end_of_entry_line() {
    skip_inline_space();
    if (!at_line_end()) fail_here("unexpected text after the value");
    next_line();
    skip_blank_lines();
  }

  /// True when the text from p_ to the end of the line is "key: ..." (a map entry).
  bool line_is_map_entry() const {
    std::size_t q = p_;
    if (at(q) == '[' || at(q) == '{') return false;
    if (at(q) == '"' || at(q) == '\'') {
      const char quote = at(q++);
      while (q < s_.size() && s_[q] != '\n' && s_[q] != quote) ++q;
      if (at(q) != quote) return false;
      ++q;
      while (at(q) == ' ') ++q;
      return at(q) == ':';
    }
    for (; q < s_.size() && s_[q] != '\n'; ++q) {
      if (s_[q] == '#' && q > p_ && (s_[q - 1] == ' ' || s_[q - 1] == '\t')) return false;
      if (s_[q] == ':' && (at(q + 1) == ' ' || at(q + 1) == '\t' || at(q + 1) == '\n' || at(q + 1) == '\r' ||
                           q + 1 >= s_.size()))
        return true;
    }
    return false;
  }

  /// The value after "key:" or "- " on the current line, or the nested block below it.
  /// @p col is the column of the entry (key or dash); a nested block must be indented
  /// further, except a sequence under a key, which YAML allows at the key's column.
  Node entry_value(int col, int depth, bool under_key) {
    skip_inline_space();
    const int vline = line_;
    std::string t = tag();
    if (at_line_end()) {
      next_line();
      skip_blank_lines();
      Node v;
      if (p_ < s_.size() && !at_marker("---") && !at_marker("...")) {
        const int c = column();
        const bool dash = at(p_) == '-' && (at(p_ + 1) == ' ' || at(p_ + 1) == '\n' || at(p_ + 1) == '\r' ||
                                            at(p_ + 1) == '\0');
        if (c > col || (under_key && c == col && dash)) {
          v = block_node(c, depth);
          if (!t.empty()) v.tag = t;
          return v;
        }
      }
      v.line = vline;
      v.tag = t;
      count(v);
      return v;
    }
    const char c = at(p_);
    Node v;
    if (c == '[' || c == '{') {
      v = flow_value(depth);
      if (!t.empty()) v.tag = t;
    } else if (c == '"' || c == '\'') {
      v.kind = Node::Kind::Scalar;
      v.line = vline;
      v.tag = t;
      count(v);
      v.text = quoted_text();
      v.quoted = true;
    } else {
      refuse_unsupported(c);
      v.kind = Node::Kind::Scalar;
      v.line = vline;
      v.tag = t;
      count(v);
      const std::size_t b = p_;
      while (p_ < s_.size() && s_[p_] != '\n' && !is_comment_start(p_)) {
        if (s_[p_] == ':' && (at(p_ + 1) == ' ' || at(p_ + 1) == '\t' || at(p_ + 1) == '\n' ||
                              at(p_ + 1) == '\r' || p_ + 1 >= s_.size()))
          fail_here("a ': ' inside a value (quote it, or start a nested map on the next line)");
        ++p_;
      }
      v.text = trim(s_.substr(b, p_ - b));
    }
    end_of_entry_line();
    // A plain value does not continue on the next line.
    if (p_ < s_.size() && column() > col && !at_marker("---") && !at_marker("..."))
      fail_here("unexpected indentation (a value continued on the next line?)");
    return v;
  }

  Node block_map(int col, int depth) {
    Node m;
    m.kind = Node::Kind::Map;
    m.line = line_;
    count(m);
    for (;;) {
      const int kline = line_;
      std::string key;
      if (at(p_) == '"' || at(p_) == '\'') {
        key = quoted_text();
        skip_inline_space();
        if (at(p_) != ':') fail_here("expected ':' after the key '" + key + "'");
      } else {
        if (at(p_) == '-' && (at(p_ + 1) == ' ' || at(p_ + 1) == '\n'))
          fail_here("a sequence entry where a key was expected");
        refuse_unsupported(at(p_));
        if (at(p_) == '[' || at(p_) == '{' || at(p_) == '?') fail_here("expected 'key: value'");
        const std::size_t b = p_;
        while (p_ < s_.size() && s_[p_] != '\n' && !is_comment_start(p_) &&
               !(s_[p_] == ':' && (at(p_ + 1) == ' ' || at(p_ + 1) == '\t' || at(p_ + 1) == '\n' ||
                                   at(p_ + 1) == '\r' || p_ + 1 >= s_.size())))
          ++p_;
        if (at(p_) != ':') fail_at(kline, "expected 'key: value'");
        key = trim(s_.substr(b, p_ - b));
      }
      if (key.empty()) fail_at(kline, "an empty key");
      ++p_;  // ':'
      add_key(m, key, kline);
      m.items.push_back(entry_value(col, depth, true));
      if (p_ >= s_.size() || at_marker("---") || at_marker("...")) return m;
      const int c = column();
      if (c < col) return m;
      if (c > col) fail_here("unexpected indentation");
    }
  }

  Node block_sequence(int col, int depth) {
    Node sq;
    sq.kind = Node::Kind::Sequence;
    sq.line = line_;
    count(sq);
    for (;;) {
      if (!(at(p_) == '-' &&
            (at(p_ + 1) == ' ' || at(p_ + 1) == '\n' || at(p_ + 1) == '\r' || at(p_ + 1) == '\0')))
        fail_here("expected '- ' (a sequence entry)");
      ++p_;
      skip_inline_space();
      if (!at_line_end() && line_is_map_entry()) {
        check_depth(depth + 1);
        sq.items.push_back(block_map(column(), depth + 1));  // "- key: value" starts a map
      } else {
        sq.items.push_back(entry_value(col, depth, false));
      }
      if (p_ >= s_.size() || at_marker("---") || at_marker("...")) return sq;
      const int c = column();
      // A sequence under a key may sit at the key's column: a non-dash line there is
      // the map's next key (the caller checks it).
      if (c < col || (c == col && !is_dash())) return sq;
      if (c > col) fail_here("unexpected indentation");
    }
  }
};

}  // namespace detail

/**
 * @brief Parses @p text (YAML subset or JSON, see the file comment) into a tree.
 * @param[in] text the document
 * @param[in] name the file name used in messages
 * @param[in] limits size, depth and node-count limits
 * @return the root node (Null for an empty document)
 * @throws InvalidArgument with argument @p name and "line N: <reason>" (or the size limit)
 */
inline Node parse_document(std::string_view text, const std::string& name, const ReadLimits& limits = {}) {
  return detail::DocumentParser(text, name, limits).parse();
}

/**
 * @brief Reads at most ReadLimits::max_bytes + 1 bytes of @p path and parses them
 * (parse_document()); a longer file is refused without reading the rest, so a device or
 * a huge file costs nothing.
 * @param[in] path the file
 * @param[in] limits size, depth and node-count limits
 * @throws InvalidArgument with argument @p path: cannot be opened, is a folder, too large,
 *         or the parse error
 */
inline Node read_document(const std::string& path, const ReadLimits& limits = {}) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw InvalidArgument(path, "cannot open the file for reading");
  std::string text;
  const std::size_t cap = limits.max_bytes + 1;
  char buf[4096];
  bool read_error = false;
  while (text.size() < cap) {
    const std::size_t want = std::min(sizeof buf, cap - text.size());
    const std::size_t got = std::fread(buf, 1, want, f);
    text.append(buf, got);
    if (got < want) {
      read_error = std::ferror(f) != 0;
      break;
    }
  }
  std::fclose(f);
  if (read_error) throw InvalidArgument(path, "cannot read the file (a folder?)");
  if (text.size() > limits.max_bytes)
    throw InvalidArgument(path, "larger than " + std::to_string(limits.max_bytes) + " bytes");
  return parse_document(text, path, limits);
}

}  // namespace io
}  // namespace stackpick
