// stackpick-detect-fixtures DIR: writes the input files the stackpick-detect contract
// tests use (docs/cell-model.md): a good synthetic frame of the reference cell (dark
// belt, white envelope line 0.895 m from the camera, five notches), a frame sequence,
// and one file for each kind of bad input.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <fstream>
#include <string>

#include <stackpick/vision/camera_file.hpp>

namespace {

void frame(int shift, cv::Mat& color, cv::Mat& depth) {
  color = cv::Mat(720, 1280, CV_8UC3, cv::Scalar(40, 40, 42));
  depth = cv::Mat(720, 1280, CV_16UC1, cv::Scalar(1000));
  cv::rectangle(color, cv::Rect(150, 274, 980, 172), cv::Scalar(215, 220, 222), cv::FILLED);
  cv::rectangle(depth, cv::Rect(150, 274, 980, 172), cv::Scalar(895), cv::FILLED);
  for (int u : {300, 480, 650, 830, 1000}) {
    const int a = u + shift > 640 ? u + shift - 8 : u + shift + 1;
    cv::rectangle(color, cv::Rect(a, 263, 8, 11), cv::Scalar(215, 220, 222), cv::FILLED);
    cv::rectangle(depth, cv::Rect(a, 263, 8, 11), cv::Scalar(895),
                  cv::FILLED);  // a notch is stack top in depth too
  }
  cv::Mat noise(color.size(), CV_8UC3);
  cv::theRNG().state = 1234u + unsigned(shift);
  cv::randu(noise, 0, 4);
  color += noise;
}

bool write(const std::string& path, const cv::Mat& m) {
  if (cv::imwrite(path, m)) return true;
  std::fprintf(stderr, "cannot write %s\n", path.c_str());
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: stackpick-detect-fixtures DIR\n");
    return 2;
  }
  const std::string d = std::string(argv[1]) + "/";
  stackpick::save_camera_file(d + "camera.yaml", stackpick::CameraFile{});
  cv::Mat c, z;
  frame(0, c, z);
  bool ok = write(d + "color.png", c) && write(d + "depth.png", z);
  cv::Mat grey, d8;
  cv::cvtColor(c, grey, cv::COLOR_BGR2GRAY);
  z.convertTo(d8, CV_8UC1, 0.25);
  ok = ok && write(d + "grey.png", grey) && write(d + "depth8.png", d8) &&
       write(d + "depth_small.png", z(cv::Rect(0, 0, 640, 360)).clone()) &&
       write(d + "depth_zero.png", cv::Mat::zeros(720, 1280, CV_16UC1));
  // Sequence: the line moves 1 px (1.4 mm) downstream per frame.
  std::ofstream csv(d + "frames.csv");
  csv << "timestamp,color,depth\n";
  for (int i = 0; i < 10; ++i) {
    frame(i, c, z);
    const std::string cn = "seq_color_" + std::to_string(i) + ".png",
                      dn = "seq_depth_" + std::to_string(i) + ".png";
    ok = ok && write(d + cn, c) && write(d + dn, z);
    csv << 0.0736 * i << "," << cn << "," << dn << "\n";
  }
  std::ofstream(d + "bad_header.csv") << "time,colour,depth\n0,color.png,depth.png\n";
  std::ofstream(d + "bad_row.csv") << "timestamp,color,depth\nzero,color.png,depth.png\n";
  std::ofstream(d + "missing_image.csv") << "timestamp,color,depth\n0,nothere.png,depth.png\n";
  // Camera files: no intrinsics, non-finite numbers.
  std::ofstream(d + "camera_no_matrix.yaml")
      << "%YAML:1.0\n---\nimage_width: 1280\nimage_height: 720\ndepth_scale: 0.001\n";
  std::ifstream good(d + "camera.yaml");
  std::string text((std::istreambuf_iterator<char>(good)), std::istreambuf_iterator<char>());
  const auto at = text.find("depth_scale:");
  if (at != std::string::npos) {
    const auto eol = text.find('\n', at);
    std::ofstream(d + "camera_nan.yaml") << text.substr(0, at) << "depth_scale: .nan" << text.substr(eol);
  }
  std::ofstream(d + "params.yaml")
      << "%YAML:1.0\n---\nhardware:\n  side_clip_px: 10\n  gamma: 2.2\nedges:\n  max_pair_distance_px: 50\n";
  std::ofstream(d + "params_unknown.yaml") << "%YAML:1.0\n---\nhardware:\n  bilateral_size: 9\n";
  std::ofstream(d + "params_bad.yaml") << "%YAML:1.0\n---\nhardware:\n  gaussian_ksize: 4\n";
  return ok ? 0 : 1;
}
