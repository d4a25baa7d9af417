// The hardware pipeline filters only the rows its colour scan reads (in column chunks
// where the line edge is slanted): on rendered frames with a level, a tilted and a
// rolled camera, a bright belt and glare, every filtered pixel it computes and every
// notch it reports are bit-identical to filtering the whole isolation rectangle (the
// thesis's full-ROI chain, HardwareNotchParams::filter_whole_roi).
#include <string>
#include <vector>

#include <stackpick/geometry/so3.hpp>

#include "catch.hpp"
#include "sanitized.hpp"
#include "sim_scoring.hpp"

using namespace stackpick;

TEST_CASE("band filtering equals whole-isolation filtering on rendered frames, level and slanted",
          "[detect][sim][filter]") {
  struct Case {
    std::string name;
    CellScene scene;
    Posed pose;
  };
  const Posed base = CameraFile::default_world_T_camera();
  std::vector<Case> cases{{"level", CellScene{}, base}};
  {
    Case c{"tilt 3 deg, roll 2 deg", CellScene{}, base};
    c.pose.linear() = c.pose.linear() *
                      Eigen::AngleAxisd(0.052, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                      Eigen::AngleAxisd(0.035, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    cases.push_back(c);
  }
  {
    Case c{"tilt -2 deg, roll -3 deg", CellScene{}, base};
    c.pose.linear() = c.pose.linear() *
                      Eigen::AngleAxisd(-0.035, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                      Eigen::AngleAxisd(-0.052, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    cases.push_back(c);
  }
  {
    Case c{"bright belt, glare", CellScene{}, base};
    c.scene.belt.albedo = {0.32, 0.33, 0.35};
    c.scene.glare.enabled = true;
    c.scene.glare.center_xy = {0.60, 0.30};
    cases.push_back(c);
  }
  HardwareNotchParams whole_p;
  whole_p.filter_whole_roi = true;
  for (const Case& c : cases) {
    INFO(c.name);
    const RgbdRenderer r(CameraIntrinsicsd{}, c.pose, ColorSensorParams{}, DepthSensorParams{});
    const RgbdFrame f = r.render(c.scene, 1.5, 41);
    HardwareNotchDetectord band(CameraModeld(), c.pose, 0.001), whole(CameraModeld(), c.pose, 0.001, whole_p);
    NotchDetectiond a, b;
    REQUIRE(band.detect(f.color, f.depth, a) == DetectionStatus::Ok);
    REQUIRE(whole.detect(f.color, f.depth, b) == DetectionStatus::Ok);
    REQUIRE(band.isolation() == whole.isolation());
    REQUIRE(a.notches.size() >= 5);
    REQUIRE(a.notches.size() == b.notches.size());
    for (std::size_t i = 0; i < a.notches.size(); ++i) CHECK(a.notches[i].world == b.notches[i].world);
    // Every pixel the band filtering wrote (a fresh detector's image is zero elsewhere).
    const cv::Rect iso = band.isolation();
    int compared = 0, differ = 0;
    for (int v = iso.y; v < iso.y + iso.height; ++v)
      for (int u = iso.x; u < iso.x + iso.width; ++u) {
        const cv::Vec3b p = band.filtered().at<cv::Vec3b>(v, u);
        if (p == cv::Vec3b(0, 0, 0)) continue;
        ++compared;
        differ += p == whole.filtered().at<cv::Vec3b>(v, u) ? 0 : 1;
      }
    CHECK(differ == 0);
    CHECK(compared >= 3 * iso.width);  // at least the three scan rows across the line
  }
}
