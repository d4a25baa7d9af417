// The --params file of stackpick-detect: cv::FileStorage YAML or JSON with optional
// sections `hardware` (HardwareNotchParams), `edges` (EdgeNotchParams), `cell`
// (NotchCellGeometry) and a top-level `roi: [x, y, w, h]` shared by both pipelines.
// Every key is checked: an unknown key or a wrong type is an error naming it.
#pragma once

#include <opencv2/core.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

#include <stackpick/vision/notch_detector_hw.hpp>
#include <stackpick/vision/notch_detector_sim.hpp>

struct ExampleDetectParams {
  stackpick::HardwareNotchParams hw{};
  stackpick::EdgeNotchParams edges{};
  stackpick::NotchCellGeometry cell{};
};

namespace detect_params_detail {

[[noreturn]] inline void fail(const std::string& file, const std::string& key, const std::string& why) {
  throw stackpick::InvalidArgument(file + ": " + key, why);
}

inline double real(const cv::FileNode& n, const std::string& file, const std::string& key) {
  if (!n.isReal() && !n.isInt()) fail(file, key, "must be a number");
  const double v = n.real();
  if (!std::isfinite(v)) fail(file, key, "must be finite");
  return v;
}

inline int integer(const cv::FileNode& n, const std::string& file, const std::string& key) {
  if (!n.isInt()) fail(file, key, "must be an integer");
  return n.operator int();
}

inline bool boolean(const cv::FileNode& n, const std::string& file, const std::string& key) {
  if (n.isInt()) return n.operator int() != 0;
  if (n.isString()) {
    const std::string s = n.string();
    if (s == "true") return true;
    if (s == "false") return false;
  }
  fail(file, key, "must be true or false");
}

inline cv::Rect rect(const cv::FileNode& n, const std::string& file, const std::string& key) {
  if (!n.isSeq() || n.size() != 4) fail(file, key, "must be [x, y, width, height]");
  int v[4];
  for (int i = 0; i < 4; ++i) v[i] = integer(n[i], file, key);
  return cv::Rect(v[0], v[1], v[2], v[3]);
}

/// Reads the sections of @p root into @p p (see the file comment).
inline void read_sections(const cv::FileNode& root, const std::string& file, ExampleDetectParams& p) {
  for (const cv::FileNode& sec : root) {
    const std::string name = sec.name();
    if (name == "roi") {
      p.hw.roi = p.edges.roi = rect(sec, file, "roi");
    } else if (name == "hardware") {
      auto& h = p.hw;
      for (const cv::FileNode& n : sec) {
        const std::string k = n.name(), key = "hardware." + k;
        if (k == "side_clip_px")
          h.side_clip_px = integer(n, file, key);
        else if (k == "top_offset_factor")
          h.top_offset_factor = real(n, file, key);
        else if (k == "gaussian_ksize")
          h.gaussian_ksize = integer(n, file, key);
        else if (k == "gaussian_sigma")
          h.gaussian_sigma = real(n, file, key);
        else if (k == "bilateral_d")
          h.bilateral_d = integer(n, file, key);
        else if (k == "bilateral_sigma_color")
          h.bilateral_sigma_color = real(n, file, key);
        else if (k == "bilateral_sigma_space")
          h.bilateral_sigma_space = real(n, file, key);
        else if (k == "box_ksize")
          h.box_ksize = integer(n, file, key);
        else if (k == "scan_fractions") {
          if (!n.isSeq() || n.size() != 3) fail(file, key, "must be a list of 3 numbers");
          for (int i = 0; i < 3; ++i) h.scan_fractions[std::size_t(i)] = real(n[i], file, key);
        } else if (k == "min_scan_hits")
          h.min_scan_hits = integer(n, file, key);
        else if (k == "threshold_fraction")
          h.threshold_fraction = real(n, file, key);
        else if (k == "noise_factor")
          h.noise_factor = real(n, file, key);
        else if (k == "min_contrast")
          h.min_contrast = real(n, file, key);
        else if (k == "width_margin_px")
          h.width_margin_px = real(n, file, key);
        else if (k == "fit_row_min")
          h.fit_row_min = real(n, file, key);
        else if (k == "fit_row_max")
          h.fit_row_max = real(n, file, key);
        else if (k == "filter_whole_roi")
          h.filter_whole_roi = boolean(n, file, key);
        else if (k == "gamma")
          h.gamma = real(n, file, key);
        else if (k == "depth_edge_px")
          h.depth_edge_px = integer(n, file, key);
        else
          fail(file, key, "unknown parameter");
      }
    } else if (name == "edges") {
      auto& e = p.edges;
      for (const cv::FileNode& n : sec) {
        const std::string k = n.name(), key = "edges." + k;
        if (k == "side_clip_px")
          e.side_clip_px = integer(n, file, key);
        else if (k == "top_offset_factor")
          e.top_offset_factor = real(n, file, key);
        else if (k == "max_saturation")
          e.max_saturation = integer(n, file, key);
        else if (k == "canny_low")
          e.canny_low = real(n, file, key);
        else if (k == "canny_high")
          e.canny_high = real(n, file, key);
        else if (k == "hough_rho")
          e.hough_rho = real(n, file, key);
        else if (k == "hough_theta")
          e.hough_theta = real(n, file, key);
        else if (k == "min_line_fraction")
          e.min_line_fraction = real(n, file, key);
        else if (k == "max_line_gap")
          e.max_line_gap = integer(n, file, key);
        else if (k == "max_slope")
          e.max_slope = real(n, file, key);
        else if (k == "max_pair_distance_px")
          e.max_pair_distance_px = integer(n, file, key);
        else
          fail(file, key, "unknown parameter");
      }
    } else if (name == "cell") {
      for (const cv::FileNode& n : sec) {
        const std::string k = n.name(), key = "cell." + k;
        if (k == "envelope_thickness")
          p.cell.envelope_thickness = real(n, file, key);
        else if (k == "notch_offset")
          p.cell.notch_offset = real(n, file, key);
        else if (k == "min_stack_height")
          p.cell.min_stack_height = real(n, file, key);
        else if (k == "max_notches")
          p.cell.max_notches = integer(n, file, key);
        else
          fail(file, key, "unknown parameter");
      }
    } else {
      fail(file, name, "unknown section (hardware, edges, cell, roi)");
    }
  }
}

}  // namespace detect_params_detail

/// Loads and checks a parameter file. @throws stackpick::InvalidArgument "<file>: <key>".
inline ExampleDetectParams load_detect_params(const std::string& file) {
  using namespace detect_params_detail;
  ExampleDetectParams p;
  // OpenCV's parser reports some malformed files with cv::Exception, others with
  // std::length_error (an empty key, ": 50") and some only when the tree is walked
  // (FileNode::name() of a damaged map): tests/fuzz/regressions/detect_params.
  cv::FileStorage fs;
  bool opened = false;
  try {
    opened = fs.open(file, cv::FileStorage::READ);
  } catch (const std::exception&) {
    fail(file, "file", "is not valid YAML/JSON for cv::FileStorage");
  }
  if (!opened) fail(file, "file", "cannot be opened");
  try {
    read_sections(fs.root(), file, p);
  } catch (const stackpick::InvalidArgument&) {
    throw;
  } catch (const std::exception&) {
    fail(file, "file", "is not valid YAML/JSON for cv::FileStorage");
  }
  try {
    stackpick::validate(p.hw);
    stackpick::validate(p.edges);
  } catch (const stackpick::InvalidArgument& e) {
    throw stackpick::InvalidArgument(file + ": " + e.argument(),
                                     std::string(e.what()).substr(e.argument().size() + 2));
  }
  return p;
}
