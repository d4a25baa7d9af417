// stackpick::io, the one reader of camera and parameter files: the formats the docs
// promise parse to the same tree, damaged files (the OpenCV hang shapes, 100 000-deep
// nesting, huge files, devices) are refused by line and name, numbers are read without
// wrapping, and the key table names the file and the key.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <unistd.h>

#include <stackpick/io/config_reader.hpp>
#include <stackpick/io/document.hpp>

#include "catch.hpp"

using namespace stackpick;
using namespace stackpick::io;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

std::string message_of(const std::string& text, const std::string& name = "f.yaml") {
  try {
    (void)parse_document(text, name);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "no throw";
}

std::string scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "stackpick_io_tests";
  std::filesystem::create_directories(dir);
  return (dir / (std::to_string(static_cast<long long>(::getpid())) + "_" + name)).string();
}

std::string repeat(const std::string& s, int n) {
  std::string out;
  out.reserve(s.size() * static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) out += s;
  return out;
}

struct Sample {
  double rate = 30;
  int count = 5;
  std::uint64_t seed = 1;
  bool flag = false;
};

const Field<Sample> kSample[] = {
    {"rate", &Sample::rate, 1, 120, "Hz"},
    {"count", &Sample::count, 1, 5, ""},
    {"seed", &Sample::seed, 0, 4294967295.0, ""},
    {"flag", &Sample::flag},
};

std::string read_error(const std::string& text) {
  Sample s;
  try {
    read_fields(parse_document(text, "c.yaml"), s, kSample, "c.yaml");
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "no throw";
}

}  // namespace

TEST_CASE("OpenCV YAML, ROS YAML without a directive and JSON give the same tree", "[io]") {
  const std::string opencv =
      "%YAML:1.0\n---\nk: !!opencv-matrix\n   rows: 1\n   cols: 3\n   dt: d\n   data: [ 1., 2.5e+02,\n      "
      "-3 ]\n"
      "name: plumb_bob   # a comment\nlist:\n  - 1\n  - \"two\"\n";
  const std::string ros =
      "k:\n  rows: 1\n  cols: 3\n  dt: d\n  data: [1., 2.5e+02, -3]\nname: plumb_bob\nlist:\n- 1\n- 'two'\n";
  const std::string json =
      "{ \"k\": { \"rows\": 1, \"cols\": 3, \"dt\": \"d\", \"data\": [ 1., 2.5e+02, -3 ] },\n \"name\": "
      "\"plumb_bob\", "
      "\"list\": [1, \"two\"] }";
  for (const std::string* t : {&opencv, &ros, &json}) {
    const Node root = parse_document(*t, "f");
    INFO(*t);
    REQUIRE(root.kind == Node::Kind::Map);
    REQUIRE(root.keys.size() == 3);
    const Node* k = root.find("k");
    REQUIRE(k);
    REQUIRE(k->find("data"));
    REQUIRE(k->find("data")->items.size() == 3);
    double v = 0;
    CHECK(parse_real(k->find("data")->items[1].text, v) == NumberStatus::Ok);
    CHECK(v == 250.0);
    CHECK(root.find("name")->text == "plumb_bob");  // the comment is not part of the value
    CHECK(root.find("list")->items[1].text == "two");
    CHECK(root.find("list")->items[1].quoted);
  }
  CHECK(parse_document(opencv, "f").find("k")->tag == "opencv-matrix");
  CHECK(parse_document("", "f").kind == Node::Kind::Null);
  CHECK(parse_document("%YAML 1.2\n---\n", "f").kind == Node::Kind::Null);
  // "- key: value" entries are maps; a sequence under a key may sit at the key's column.
  const Node seq = parse_document("a:\n- x: 1\n  y: 2\n- [3, 4]\nb: {c: 1, d: [5]}\n", "f");
  CHECK(seq.find("a")->items[0].find("y")->text == "2");
  CHECK(seq.find("b")->find("d")->items[0].text == "5");
}

TEST_CASE("100 000-deep JSON and YAML flow nesting is refused before it recurses", "[io][errors]") {
  const int n = 100000;
  const std::string json = repeat("{\"a\":", n) + "1" + repeat("}", n);
  const std::string flow = "a: " + repeat("[", n) + "1" + repeat("]", n) + "\n";
  CHECK_THAT(message_of(json, "d.json"), StartsWith("d.json: line 1: nested deeper than 32 levels"));
  CHECK_THAT(message_of(flow), StartsWith("f.yaml: line 1: nested deeper than 32 levels"));
  std::string block;
  for (int i = 0; i < 100; ++i) block += std::string(static_cast<std::size_t>(i), ' ') + "k:\n";
  CHECK_THAT(message_of(block), Contains("nested deeper than 32 levels"));
  // 32 levels are fine.
  CHECK_NOTHROW(parse_document(repeat("[", 32) + repeat("]", 32), "f"));
}

TEST_CASE("the files OpenCV 4.6's YAML parser hangs on are refused by line", "[io][errors]") {
  const std::string dir = std::string(STACKPICK_TEST_DATA_DIR) + "/../fuzz/known_hangs/";
  int files = 0;
  for (const auto& sub : {"camera_file", "detect_params"})
    for (const auto& e : std::filesystem::directory_iterator(dir + sub)) {
      ++files;
      const std::string path = e.path().string();
      INFO(path);
      try {
        (void)read_document(path);
        FAIL("accepted");
      } catch (const InvalidArgument& ex) {
        CHECK(ex.argument() == path);
        CHECK(std::string(ex.what()).find('\n') == std::string::npos);
      }
    }
  CHECK(files >= 30);
  CHECK_THAT(message_of("%YAML:1.0\n---\n  a: 1\n----\n"), StartsWith("f.yaml: line 4: "));
  CHECK_THAT(message_of("%YAML:1.0\n---\n   a: 1\nx---y\n"), StartsWith("f.yaml: line 4: "));
  CHECK_THAT(message_of("%YAML:1.0\n---\na: 1\n---\nb: 2\n"), Contains("a second document"));
}

TEST_CASE("damaged YAML is refused with the line and the reason", "[io][errors]") {
  CHECK_THAT(message_of("a: 1\n: 50\n"), StartsWith("f.yaml: line 2: an empty key"));
  CHECK_THAT(message_of("a: 1\na: 2\n"), Contains("line 2: the key 'a' appears twice"));
  CHECK_THAT(message_of("a:\n\tb: 1\n"), Contains("line 2: a tab in the indentation"));
  CHECK_THAT(message_of("a: &x 1\n"), Contains("anchors and aliases"));
  CHECK_THAT(message_of("a: |\n  text\n"), Contains("block scalars"));
  CHECK_THAT(message_of("a: b: c\n"), Contains("a ': ' inside a value"));
  CHECK_THAT(message_of("a: [1, 2\n"), Contains("unterminated '['"));
  CHECK_THAT(message_of("a: \"open\n"), Contains("unterminated quoted string"));
  CHECK_THAT(message_of("a: 1\n  b: 2\n"), Contains("line 2: unexpected indentation"));
  CHECK_THAT(message_of(std::string("a: 1\x00\n", 6)), Contains("control character 0"));
  CHECK_THAT(message_of("{\"a\": 1} x"), Contains("text after the end"));
  CHECK_THAT(message_of("[1,,2]"), Contains("an empty entry"));
}

TEST_CASE("read_document refuses large files, devices and folders without reading them whole",
          "[io][errors]") {
  const std::string big = scratch("big.yaml");
  {
    std::ofstream out(big);
    const std::string line = "k: 1\n";
    for (int i = 0; i < (1 << 20) / 5 + 10; ++i) out << line;
  }
  CHECK_THROWS_WITH(read_document(big), StartsWith(big + ": larger than 1048576 bytes"));
  std::remove(big.c_str());
  CHECK_THROWS_WITH(read_document("/dev/zero"), StartsWith("/dev/zero: "));
  CHECK_THROWS_WITH(read_document(std::string(STACKPICK_TEST_DATA_DIR)), Contains("cannot read the file"));
  CHECK_THROWS_WITH(read_document(scratch("missing.yaml")), Contains("cannot open the file"));
}

TEST_CASE("numbers are read exactly or refused, never wrapped", "[io]") {
  long long i = 0;
  CHECK(parse_integer("4294967297", i) == NumberStatus::Ok);
  CHECK(i == 4294967297LL);
  CHECK(parse_integer("-9223372036854775808", i) == NumberStatus::Ok);
  CHECK(parse_integer("9223372036854775808", i) == NumberStatus::Overflow);
  CHECK(parse_integer("99999999999999999999", i) == NumberStatus::Overflow);
  CHECK(parse_integer("1.0", i) == NumberStatus::NotANumber);
  CHECK(parse_integer("0x10", i) == NumberStatus::NotANumber);
  double d = 0;
  CHECK(parse_real("1e-320", d) == NumberStatus::Ok);
  CHECK(d > 0);
  CHECK(d < 1e-300);
  CHECK(parse_real("0.", d) == NumberStatus::Ok);
  CHECK(d == 0.0);
  CHECK(parse_real("-.5E+1", d) == NumberStatus::Ok);
  CHECK(d == -5.0);
  CHECK(parse_real("1e400", d) == NumberStatus::Ok);
  CHECK(std::isinf(d));
  CHECK(parse_real(".NaN", d) == NumberStatus::Ok);
  CHECK(std::isnan(d));
  for (const char* bad : {"nan", "inf", "1e", "e5", ".", "1,5", "0x1p3", " 1", "1 "})
    CHECK(parse_real(bad, d) == NumberStatus::NotANumber);
}

TEST_CASE("the key table names the file and the key for every kind of bad value", "[io][errors]") {
  Sample s;
  read_fields(parse_document("rate: 60\ncount: 3\nseed: 0\nflag: true\n", "c.yaml"), s, kSample, "c.yaml");
  CHECK(s.rate == 60);
  CHECK(s.count == 3);
  CHECK(s.seed == 0);
  CHECK(s.flag);
  CHECK(read_error("rate: 1e9\n") == "c.yaml: rate: must be in [1, 120] Hz, got 1e9 (line 1)");
  CHECK(read_error("count: 4294967297\n") == "c.yaml: count: must be in [1, 5], got 4294967297 (line 1)");
  CHECK(read_error("seed: -1\n") == "c.yaml: seed: must be in [0, 4294967295], got -1 (line 1)");
  CHECK(read_error("seed: 1e23\n") == "c.yaml: seed: must be an integer, got '1e23' (line 1)");
  CHECK_THAT(read_error("seed: 99999999999999999999\n"), Contains("does not fit in 64 bits"));
  CHECK(read_error("rate: .nan\n") == "c.yaml: rate: must be finite, got '.nan' (line 1)");
  CHECK(read_error("rate: \"30\"\n") == "c.yaml: rate: must be a number, got '30' (line 1)");
  CHECK(read_error("flag: maybe\n") == "c.yaml: flag: must be true or false, got 'maybe' (line 1)");
  CHECK(read_error("rate:\n") == "c.yaml: rate: has no value (line 1)");
  CHECK_THAT(read_error("rat: 30\n"),
             StartsWith("c.yaml: rat: unknown key (known: rate, count, seed, flag)"));
  CHECK_THAT(read_error("- 1\n- 2\n"), StartsWith("c.yaml: top level: must be a map"));
}
