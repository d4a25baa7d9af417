/**
 * @file
 * @brief Forwarding header, kept for one release: the contents moved to tracking/notch_tracker.hpp.
 * Include those instead; this file will be removed in the next release.
 */
#pragma once

#if defined(STACKPICK_WARN_MOVED_HEADERS)
#pragma message("stackpick/vision/notch_tracker.hpp moved to tracking/notch_tracker.hpp")
#endif

#include "stackpick/tracking/notch_tracker.hpp"
