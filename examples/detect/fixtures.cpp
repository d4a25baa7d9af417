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
#include <vector>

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
  // Out-of-range camera files (docs/errors.md): the cell-model layout with one change.
  const auto camera_text = [](const std::string& size, const std::string& k, const std::string& dt) {
    return "%YAML:1.0\n---\n" + size +
           "\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: " + dt + "\n   data: [ " + k +
           " ]\ndistortion_model: none\ndepth_scale: 0.001\n"
           "world_T_camera: [ 0., 1., 0., 0.80, 1., 0., 0., 0., 0., 0., -1., 1.0, 0., 0., 0., 1. ]\n";
  };
  const std::string hd = "image_width: 1280\nimage_height: 720",
                    k_good = "640., 0., 640., 0., 640., 360., 0., 0., 1.";
  std::ofstream(d + "camera_pp.yaml") << camera_text(hd, "640., 0., 1e12, 0., 640., 1e12, 0., 0., 1.", "d");
  std::ofstream(d + "camera_fx.yaml") << camera_text(hd, "1e-300, 0., 640., 0., 640., 360., 0., 0., 1.", "d");
  std::ofstream(d + "camera_dt.yaml") << camera_text(hd, k_good, "u");
  std::ofstream(d + "camera_wide.yaml")
      << camera_text("image_width: 2147483647\nimage_height: 720", k_good, "d");
  std::ofstream(d + "camera_tiny.yaml")
      << camera_text("image_width: 20\nimage_height: 20", "20., 0., 10., 0., 20., 10., 0., 0., 1.", "d");
  ok = ok && write(d + "tiny_color.png", cv::Mat(20, 20, CV_8UC3, cv::Scalar(90, 90, 90))) &&
       write(d + "tiny_depth.png", cv::Mat(20, 20, CV_16UC1, cv::Scalar(1000)));
  // A PNG whose header claims 100000 x 100000 pixels (only the signature and IHDR).
  {
    const unsigned char png[] = {0x89, 'P',  'N', 'G', '\r', '\n', 0x1A, '\n', 0,    0, 0,
                                 13,   'I',  'H', 'D', 'R',  0,    1,    0x86, 0xA0, 0, 1,
                                 0x86, 0xA0, 8,   2,   0,    0,    0,    0,    0,    0, 0};
    std::ofstream(d + "huge_header.png", std::ios::binary)
        .write(reinterpret_cast<const char*>(png), sizeof png);
  }
  // The colour frame with a damaged ancillary chunk: libpng warns on stderr by itself.
  {
    std::vector<uchar> buf;
    frame(0, c, z);
    cv::imencode(".png", c, buf);
    const unsigned char text_chunk[] = {0, 0,   0,   5,   't',  'E',  'X',  't', 'a',
                                        0, 'b', 'c', 'd', 0xDE, 0xAD, 0xBE, 0xEF};
    buf.insert(buf.begin() + 33, text_chunk, text_chunk + sizeof text_chunk);  // after the IHDR chunk
    std::ofstream(d + "warn.png", std::ios::binary)
        .write(reinterpret_cast<const char*>(buf.data()), std::streamsize(buf.size()));
  }
  std::ofstream(d + "params_thick.yaml") << "cell:\n  envelope_thickness: 1e300\n";
  std::ofstream(d + "params_list.yaml") << "- hardware\n- edges\n";
  std::ofstream(d + "frames_tiny_ts.csv") << "timestamp,color,depth\n1e-320,seq_color_0.png,seq_depth_0.png\n"
                                             "0.0736,seq_color_1.png,seq_depth_1.png\n";
  {
    std::ofstream many(d + "frames_too_many.csv");
    many << "timestamp,color,depth\n";
    for (int i = 0; i <= 100000; ++i) many << i << ",color.png,depth.png\n";
  }
  return ok ? 0 : 1;
}
