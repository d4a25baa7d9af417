/**
 * @file
 * @brief Forwarding header, kept for one release: the contents moved to tracking/conveyor_estimator.hpp, tracking/consecutive_frame_velocity.hpp, pick/from_tracking.hpp.
 * Include those instead; this file will be removed in the next release.
 */
#pragma once

#if defined(STACKPICK_WARN_MOVED_HEADERS)
#pragma message( \
    "stackpick/vision/conveyor_estimator.hpp moved to tracking/conveyor_estimator.hpp, tracking/consecutive_frame_velocity.hpp, pick/from_tracking.hpp")
#endif

#include "stackpick/tracking/conveyor_estimator.hpp"
#include "stackpick/tracking/consecutive_frame_velocity.hpp"
#include "stackpick/pick/from_tracking.hpp"
