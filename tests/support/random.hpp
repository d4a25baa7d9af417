// Seeded random geometry for property tests. Every test uses a fixed seed.
#pragma once

#include <cmath>
#include <random>

#include <stackpick/geometry/so3.hpp>
#include <stackpick/geometry/types.hpp>

namespace stackpick::test {

/// A reproducible source of random rotations, poses and vectors.
class Random {
 public:
  explicit Random(std::uint64_t seed) : gen_(seed) {}

  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen_); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(gen_); }

  Eigen::Vector3d vector(double scale = 1.0) {
    return Eigen::Vector3d(uniform(-scale, scale), uniform(-scale, scale), uniform(-scale, scale));
  }
  Eigen::Vector3d unit() {
    Eigen::Vector3d v;
    do {
      v = vector();
    } while (v.norm() < 1e-3 || v.norm() > 1.0);
    return v.normalized();
  }
  /// Rotation angle in [0, π]; one draw in five lands within 1e-12..1e-3 of π, one in
  /// ten within 1e-9 of 0: the places where exp/log formulas lose accuracy.
  double angle() {
    const int kind = integer(0, 9);
    if (kind < 2) return pi<double> - std::pow(10.0, uniform(-12.0, -3.0));
    if (kind == 2) return std::pow(10.0, uniform(-12.0, -9.0));
    return uniform(0.0, pi<double>);
  }
  Eigen::Vector3d rotation_vector() { return unit() * angle(); }
  Eigen::Matrix3d rotation() { return detail::exp_so3_unchecked<double>(rotation_vector()); }
  Posed pose(double translation_scale = 2.0) {
    Posed T = Posed::Identity();
    T.linear() = rotation();
    T.translation() = vector(translation_scale);
    return T;
  }
  std::mt19937_64& engine() { return gen_; }

 private:
  std::mt19937_64 gen_;
};

}  // namespace stackpick::test
