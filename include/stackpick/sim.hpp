/**
 * @file
 * @brief Umbrella header of stackpick::sim (adds OpenCV): the RGB-D simulator of the cell
 * (analytic scene, sensor models, renderer, exact ground truth). It uses the vision
 * module's camera model (one projection code path) and never its detectors.
 */
#pragma once

#include "stackpick/core.hpp"
#include "stackpick/sim/ground_truth.hpp"
#include "stackpick/sim/renderer.hpp"
#include "stackpick/sim/scene.hpp"
#include "stackpick/sim/sensor.hpp"
