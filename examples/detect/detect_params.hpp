// The --params file of stackpick-detect: YAML or JSON (read by stackpick::io, the one
// reader of camera and parameter files) with optional sections `hardware`
// (HardwareNotchParams), `edges` (EdgeNotchParams), `cell` (NotchCellGeometry) and a
// top-level `roi: [x, y, w, h]` shared by both pipelines. Every key has a type, a range
// and a unit (the tables below; docs/detection.md): an unknown key, a wrong type, a
// value out of range or an integer that does not fit is an error naming the file and
// the key.
#pragma once

#include <string>

#include <stackpick/io/config_reader.hpp>
#include <stackpick/io/document.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>
#include <stackpick/vision/edges_notch_detector.hpp>

struct ExampleDetectParams {
  stackpick::HardwareNotchParams hw{};
  stackpick::EdgeNotchParams edges{};
  stackpick::NotchCellGeometry cell{};
};

namespace detect_params_detail {

using stackpick::io::Field;
using stackpick::io::Node;
using HW = stackpick::HardwareNotchParams;
using ED = stackpick::EdgeNotchParams;
using CG = stackpick::NotchCellGeometry;

/// Largest image side a camera file accepts (vision/camera_file.hpp), px.
constexpr double kMaxSide = 16384;

inline cv::Rect read_rect(const Node& n, const std::string& file, const std::string& key) {
  const auto v = stackpick::io::to_real_list(n, file, key, 4, 4, 0, kMaxSide, "px");
  int r[4];
  for (int i = 0; i < 4; ++i) {
    r[i] = static_cast<int>(v[std::size_t(i)]);
    if (r[i] != v[std::size_t(i)])
      stackpick::io::fail(file, key, &n, "must be [x, y, width, height] in whole pixels");
  }
  return cv::Rect(r[0], r[1], r[2], r[3]);
}

inline const Field<HW> kHardware[] = {
    {"side_clip_px", &HW::side_clip_px, 0, 1000, "px"},
    {"top_offset_factor", &HW::top_offset_factor, 0, 20, ""},
    {"gaussian_ksize", &HW::gaussian_ksize, 1, 31, "px"},
    {"gaussian_sigma", &HW::gaussian_sigma, 0, 20, "px"},
    {"bilateral_d", &HW::bilateral_d, 1, 25, "px"},
    {"bilateral_sigma_color", &HW::bilateral_sigma_color, 0, 1000, "grey levels"},
    {"bilateral_sigma_space", &HW::bilateral_sigma_space, 0, 1000, "px"},
    {"box_ksize", &HW::box_ksize, 1, 31, "px"},
    {"scan_fractions",
     +[](const Node& n, HW& h, const std::string& file, const std::string& key) {
       const auto v = stackpick::io::to_real_list(n, file, key, 3, 3, 0, 1, "");
       for (std::size_t i = 0; i < 3; ++i) h.scan_fractions[i] = v[i];
     }},
    {"min_scan_hits", &HW::min_scan_hits, 1, 3, ""},
    {"threshold_fraction", &HW::threshold_fraction, 0, 1, ""},
    {"noise_factor", &HW::noise_factor, 0, 100, "noise sigmas"},
    {"min_contrast", &HW::min_contrast, 0, 255, "grey levels"},
    {"width_margin_px", &HW::width_margin_px, 0, 100, "px"},
    {"fit_row_min", &HW::fit_row_min, 0, 1, ""},
    {"fit_row_max", &HW::fit_row_max, 0, 1, ""},
    {"filter_whole_roi", &HW::filter_whole_roi},
    {"gamma", &HW::gamma, 0.1, 10, ""},
    {"depth_edge_px", &HW::depth_edge_px, 0, 50, "px"},
};

inline const Field<ED> kEdges[] = {
    {"side_clip_px", &ED::side_clip_px, 0, 1000, "px"},
    {"top_offset_factor", &ED::top_offset_factor, 0, 20, ""},
    {"max_saturation", &ED::max_saturation, 0, 255, ""},
    {"canny_low", &ED::canny_low, 0, 10000, ""},
    {"canny_high", &ED::canny_high, 0, 10000, ""},
    {"hough_rho", &ED::hough_rho, 0.1, 100, "px"},
    {"hough_theta", &ED::hough_theta, 1e-4, 3.14159, "rad"},
    {"min_line_fraction", &ED::min_line_fraction, 0, 1, ""},
    {"max_line_gap", &ED::max_line_gap, 0, 1000, "px"},
    {"max_slope", &ED::max_slope, 0, 10, ""},
    {"max_pair_distance_px", &ED::max_pair_distance_px, 1, 10000, "px"},
};

// Paper envelopes are 0.05–5 mm thick; a notch sticks out 1–100 mm; the stack-top
// threshold 5–500 mm; a frame holds at most 256 notches.
inline const Field<CG> kCell[] = {
    {"envelope_thickness", &CG::envelope_thickness, 5e-5, 0.005, "m"},
    {"notch_offset", &CG::notch_offset, 0.001, 0.1, "m"},
    {"min_stack_height", &CG::min_stack_height, 0.005, 0.5, "m"},
    {"max_notches", &CG::max_notches, 1, 256, ""},
};

inline const Field<ExampleDetectParams> kTop[] = {
    {"roi", +[](const Node& n, ExampleDetectParams& p, const std::string& file,
                const std::string& key) { p.hw.roi = p.edges.roi = read_rect(n, file, key); }},
    {"hardware", +[](const Node& n, ExampleDetectParams& p, const std::string& file,
                     const std::string& key) { stackpick::io::read_fields(n, p.hw, kHardware, file, key); }},
    {"edges", +[](const Node& n, ExampleDetectParams& p, const std::string& file,
                  const std::string& key) { stackpick::io::read_fields(n, p.edges, kEdges, file, key); }},
    {"cell", +[](const Node& n, ExampleDetectParams& p, const std::string& file,
                 const std::string& key) { stackpick::io::read_fields(n, p.cell, kCell, file, key); }},
};

}  // namespace detect_params_detail

/// Reads and checks a parameter document already parsed (the fuzzer's entry point).
/// @throws stackpick::InvalidArgument "<file>: <key>".
inline ExampleDetectParams detect_params_from_document(const stackpick::io::Node& root,
                                                       const std::string& file) {
  using namespace detect_params_detail;
  ExampleDetectParams p;
  if (root.kind != Node::Kind::Null) stackpick::io::read_fields(root, p, kTop, file);
  try {
    stackpick::validate(p.hw);
    stackpick::validate(p.edges);
  } catch (const stackpick::InvalidArgument& e) {
    throw stackpick::InvalidArgument(file + ": " + e.argument(),
                                     std::string(e.what()).substr(e.argument().size() + 2));
  }
  return p;
}

/// Loads and checks a parameter file. @throws stackpick::InvalidArgument "<file>: <key>".
inline ExampleDetectParams load_detect_params(const std::string& file) {
  return detect_params_from_document(stackpick::io::read_document(file), file);
}
