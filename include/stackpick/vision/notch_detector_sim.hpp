/**
 * @file
 * @brief Forwarding header, kept for one release: the contents moved to vision/edges_notch_detector.hpp.
 * Include that instead; this file will be removed in the next release.
 */
#pragma once

#if defined(STACKPICK_WARN_MOVED_HEADERS)
#pragma message("stackpick/vision/notch_detector_sim.hpp moved to vision/edges_notch_detector.hpp")
#endif

#include "stackpick/vision/edges_notch_detector.hpp"
