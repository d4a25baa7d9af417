// A header that breaks three include rules: the checker must report each.
#pragma once
#include <opencv2/core.hpp>
#include "stackpick/vision/camera_model.hpp"
inline void bad() { std::cout << "no printing in include/"; }
