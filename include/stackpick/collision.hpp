/**
 * @file
 * @brief Umbrella header of stackpick::collision (Eigen only): capsule and box
 * distances, the UR10 capsule model with the thesis's gripper, the reference cell's
 * obstacles, the per-configuration and swept checker, and the grip check.
 */
#pragma once

#include "stackpick/collision/cell_obstacles.hpp"
#include "stackpick/collision/checker.hpp"
#include "stackpick/collision/distance.hpp"
#include "stackpick/collision/grip_check.hpp"
#include "stackpick/collision/shapes.hpp"
#include "stackpick/collision/ur_model.hpp"
#include "stackpick/planning/checker_obstacle_check.hpp"
