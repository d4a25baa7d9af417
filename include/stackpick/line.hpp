/**
 * @file
 * @brief Umbrella header of the packing-line module (Eigen only): several arms along
 * one belt, their work areas, the timed cycle model, dispatch policies and sizing
 * (docs/line.md).
 */
#pragma once

#include "stackpick/line/belt_queue.hpp"
#include "stackpick/line/cycle_timing.hpp"
#include "stackpick/line/dispatch.hpp"
#include "stackpick/line/line_arm.hpp"
#include "stackpick/line/packing_line.hpp"
#include "stackpick/line/sizing.hpp"
#include "stackpick/line/timed_arm.hpp"
#include "stackpick/line/work_area.hpp"
