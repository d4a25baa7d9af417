// stackpick-detect: the perception pipeline (thesis chapter 4) on files.
//
//   stackpick-detect --camera camera.yaml --color color.png --depth depth.png [--overlay out.png]
//   stackpick-detect --camera camera.yaml --sequence frames.csv
//       [--params detect.yaml] [--pipeline depth|edges] [--json out.json]
//
// Prints one JSON document (docs/cell-model.md "The detection command") to --json or
// stdout. Bad input: one line on stderr naming the file and the field, exit code 2,
// nothing on stdout. The command itself is detect_app::run_detect() (detect_app.hpp),
// which tests/fuzz drives with arbitrary arguments.
#include <unistd.h>

#include <iostream>

#include "detect_app.hpp"

int main(int argc, char** argv) {
  stackpick_tools::ignore_file_size_signal();  // a write past `ulimit -f` is an error, not SIGXFSZ
  detect_app::RunOptions opt;
  opt.progress = ::isatty(2) != 0;
  return detect_app::run_detect(argc, argv, std::cout, std::cerr, opt);
}
