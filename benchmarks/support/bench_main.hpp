// Shared main for stackpick's benchmarks: runs Google Benchmark as usual, then prints
// the speed ratios (of CPU time) each benchmark file declares (ours against a peer measured in the
// same run). Ratios, not absolute times, are what the README reports: this is a noisy
// 2-core machine.
//
//   STACKPICK_BENCH_RATIO("servo step vs KDL", "BM_Kdl_ServoStep", "BM_Stackpick_ServoStep");
//   STACKPICK_BENCH_MAIN()
#pragma once

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace stackpick::bench {

struct Ratio {
  std::string label, slower, faster;  // ratio = time(slower) / time(faster)
};

inline std::vector<Ratio>& ratios() {
  static std::vector<Ratio> r;
  return r;
}

struct Headline {
  std::string label, prefix;  // the smallest of the ratios whose label starts with prefix
};

inline std::vector<Headline>& headlines() {
  static std::vector<Headline> h;
  return h;
}

struct HeadlineRegistrar {
  HeadlineRegistrar(const char* label, const char* prefix) { headlines().push_back({label, prefix}); }
};

struct RatioRegistrar {
  RatioRegistrar(const char* label, const char* numerator, const char* denominator) {
    ratios().push_back({label, numerator, denominator});
  }
};

/// Console output as usual, plus a record of each benchmark's time per iteration (ns).
class RecordingReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      if (run.error_occurred) continue;
      if (run.run_type == Run::RT_Aggregate && run.aggregate_name != "median") continue;
      std::string name = run.benchmark_name();
      const auto slash = name.find("_median");
      if (slash != std::string::npos) name = name.substr(0, slash);
      // CPU time, not wall time: on a shared machine wall time also counts the time the
      // process waited for a core, which skews ratios between benchmarks run minutes apart.
      const double ns = run.GetAdjustedCPUTime();  // in the run's time unit
      const double scale = run.time_unit == benchmark::kMicrosecond   ? 1e3
                           : run.time_unit == benchmark::kMillisecond ? 1e6
                           : run.time_unit == benchmark::kSecond      ? 1e9
                                                                      : 1.0;
      times[name] = ns * scale;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> times;
};

inline int run_main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RecordingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  bool header = false;
  std::vector<std::pair<std::string, double>> printed;
  for (const Ratio& r : ratios()) {
    // Match by prefix so that argument suffixes ("/1000") can be left off.
    auto find = [&](const std::string& key) -> const double* {
      for (const auto& [name, t] : reporter.times)
        if (name == key || name.rfind(key + "/", 0) == 0) return &t;
      return nullptr;
    };
    const double* a = find(r.slower);
    const double* b = find(r.faster);
    if (!a || !b) continue;
    if (!header) {
      std::printf("\nratios (time of the first / time of the second; > 1 means the second is faster):\n");
      header = true;
    }
    std::printf("RATIO  %-52s %8.2fx   (%s / %s)\n", r.label.c_str(), *a / *b, r.slower.c_str(),
                r.faster.c_str());
    printed.emplace_back(r.label, *a / *b);
  }
  for (const Headline& h : headlines()) {
    double worst = 0;
    int n = 0;
    for (const auto& [label, value] : printed)
      if (label.rfind(h.prefix, 0) == 0 && (n++ == 0 || value < worst)) worst = value;
    if (n > 0)
      std::printf("RATIO  %-52s %8.2fx   (worst of %d: %s...)\n", h.label.c_str(), worst, n,
                  h.prefix.c_str());
  }
  benchmark::Shutdown();
  return 0;
}

}  // namespace stackpick::bench

#define STACKPICK_BENCH_CAT2(a, b) a##b
#define STACKPICK_BENCH_CAT(a, b) STACKPICK_BENCH_CAT2(a, b)
/// Declares a ratio to print after the run: time(numerator) / time(denominator).
#define STACKPICK_BENCH_RATIO(label, numerator, denominator)                                 \
  static ::stackpick::bench::RatioRegistrar STACKPICK_BENCH_CAT(stackpick_ratio_, __LINE__)( \
      label, numerator, denominator)
/// Declares a headline to print after the ratios: the worst (smallest) of the ratios
/// whose label starts with @p prefix.
#define STACKPICK_BENCH_HEADLINE(label, prefix)                                                          \
  static ::stackpick::bench::HeadlineRegistrar STACKPICK_BENCH_CAT(stackpick_headline_, __LINE__)(label, \
                                                                                                  prefix)
/// The benchmark executable's main().
#define STACKPICK_BENCH_MAIN() \
  int main(int argc, char** argv) { return ::stackpick::bench::run_main(argc, argv); }
