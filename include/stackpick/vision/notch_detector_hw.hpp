/**
 * @file
 * @brief Forwarding header, kept for one release: the contents moved to vision/hardware_notch_detector.hpp.
 * Include that instead; this file will be removed in the next release.
 */
#pragma once

#if defined(STACKPICK_WARN_MOVED_HEADERS)
#pragma message("stackpick/vision/notch_detector_hw.hpp moved to vision/hardware_notch_detector.hpp")
#endif

#include "stackpick/vision/hardware_notch_detector.hpp"
