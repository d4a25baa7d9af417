/**
 * @file
 * @brief Umbrella header of stackpick::vision (adds OpenCV): camera model,
 * registration, deprojection, notch detection and stack dimensions. The RGB-D simulator
 * has its own umbrella, stackpick/sim.hpp (component stackpick::sim).
 */
#pragma once

#include "stackpick/core.hpp"
#include "stackpick/vision/camera_file.hpp"
#include "stackpick/vision/camera_model.hpp"
#include "stackpick/vision/depth_uncertainty.hpp"
#include "stackpick/vision/deprojection.hpp"
#include "stackpick/vision/plane_fit.hpp"
#include "stackpick/vision/registration.hpp"
#include "stackpick/vision/detection_types.hpp"
#include "stackpick/vision/hardware_notch_detector.hpp"
#include "stackpick/vision/edges_notch_detector.hpp"
#include "stackpick/vision/notch_cell_geometry.hpp"
#include "stackpick/vision/stack_dimensions.hpp"
