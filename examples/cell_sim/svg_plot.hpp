// Minimal hand-written SVG line plots: axes with ticks, labels, several polylines, a
// legend and optional dashed horizontal reference lines. No dependencies.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

namespace cellsim {

struct Series {
  std::string label;
  std::string color;
  std::vector<double> x, y;
  bool dashed = false;
};

struct Plot {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
  bool equal_aspect = false;  ///< same scale on both axes (paths in metres)
  double width = 760, height = 460;
};

namespace detail {
inline double nice_step(double range, int target) {
  const double raw = range / std::max(1, target);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double m = raw / p;
  return (m < 1.5 ? 1 : m < 3 ? 2 : m < 7 ? 5 : 10) * p;
}
inline std::string fmt(double v) {
  char b[32];
  if (std::abs(v) < 1e-12) v = 0;
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}
inline std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else
      o += c;
  }
  return o;
}
}  // namespace detail

/// Writes @p p to @p path; returns false when the file cannot be written.
inline bool write_svg(const Plot& p, const std::string& path) {
  using namespace detail;
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& s : p.series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  if (!(x1 >= x0)) x0 = 0, x1 = 1;
  if (!(y1 >= y0)) y0 = 0, y1 = 1;
  if (x1 - x0 < 1e-12) x0 -= 0.5, x1 += 0.5;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  const double padx = 0.04 * (x1 - x0), pady = 0.06 * (y1 - y0);
  x0 -= padx, x1 += padx, y0 -= pady, y1 += pady;
  const double L = 80, R = 190, T = 46, B = 58;
  const double W = p.width - L - R, H = p.height - T - B;
  if (p.equal_aspect) {  // grow the smaller range so one metre is as long on both axes
    const double sx = (x1 - x0) / W, sy = (y1 - y0) / H;
    if (sx > sy) {
      const double c = 0.5 * (y0 + y1), h = 0.5 * sx * H;
      y0 = c - h, y1 = c + h;
    } else {
      const double c = 0.5 * (x0 + x1), h = 0.5 * sy * W;
      x0 = c - h, x1 = c + h;
    }
  }
  auto X = [&](double v) { return L + (v - x0) / (x1 - x0) * W; };
  auto Y = [&](double v) { return T + H - (v - y0) / (y1 - y0) * H; };
  std::ofstream o(path);
  if (!o) return false;
  char b[256];
  std::snprintf(
      b, sizeof b,
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\" "
      "font-family=\"sans-serif\" font-size=\"13\">\n",
      p.width, p.height, p.width, p.height);
  o << b << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o << "<text x=\"" << L + W / 2
    << "\" y=\"26\" text-anchor=\"middle\" font-size=\"16\" font-weight=\"bold\">" << esc(p.title)
    << "</text>\n";
  // grid and ticks
  const double dx = nice_step(x1 - x0, 8), dy = nice_step(y1 - y0, 6);
  for (double v = std::ceil(x0 / dx) * dx; v <= x1 + 1e-12; v += dx) {
    o << "<line x1=\"" << X(v) << "\" y1=\"" << T << "\" x2=\"" << X(v) << "\" y2=\"" << T + H
      << "\" stroke=\"#e4e4e4\"/>\n<text x=\"" << X(v) << "\" y=\"" << T + H + 18
      << "\" text-anchor=\"middle\">" << fmt(v) << "</text>\n";
  }
  for (double v = std::ceil(y0 / dy) * dy; v <= y1 + 1e-12; v += dy) {
    o << "<line x1=\"" << L << "\" y1=\"" << Y(v) << "\" x2=\"" << L + W << "\" y2=\"" << Y(v)
      << "\" stroke=\"#e4e4e4\"/>\n<text x=\"" << L - 6 << "\" y=\"" << Y(v) + 4 << "\" text-anchor=\"end\">"
      << fmt(v) << "</text>\n";
  }
  o << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << W << "\" height=\"" << H
    << "\" fill=\"none\" stroke=\"black\"/>\n";
  o << "<text x=\"" << L + W / 2 << "\" y=\"" << p.height - 14 << "\" text-anchor=\"middle\">"
    << esc(p.xlabel) << "</text>\n";
  o << "<text transform=\"translate(20," << T + H / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
    << esc(p.ylabel) << "</text>\n";
  o << "<clipPath id=\"c\"><rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << W << "\" height=\"" << H
    << "\"/></clipPath>\n";
  int row = 0;
  for (const auto& s : p.series) {
    o << "<polyline clip-path=\"url(#c)\" fill=\"none\" stroke=\"" << s.color << "\" stroke-width=\"1.6\""
      << (s.dashed ? " stroke-dasharray=\"6,4\"" : "") << " points=\"";
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      std::snprintf(b, sizeof b, "%.1f,%.1f ", X(s.x[i]), Y(s.y[i]));
      o << b;
    }
    o << "\"/>\n";
    const double ly = T + 10 + 20 * row++;
    o << "<line x1=\"" << L + W + 12 << "\" y1=\"" << ly << "\" x2=\"" << L + W + 36 << "\" y2=\"" << ly
      << "\" stroke=\"" << s.color << "\" stroke-width=\"2\"" << (s.dashed ? " stroke-dasharray=\"6,4\"" : "")
      << "/>\n<text x=\"" << L + W + 42 << "\" y=\"" << ly + 4 << "\">" << esc(s.label) << "</text>\n";
  }
  o << "</svg>\n";
  o.close();  // the last buffer reaches the disk here: a full disk fails the close
  return !o.fail();
}

}  // namespace cellsim
