/**
 * @file
 * @brief Forwarding header, kept for one release: the contents moved to
 * vision/notch_cell_geometry.hpp (NotchCellGeometry), vision/detail/image_utils.hpp and
 * vision/detail/detection_core.hpp. Include those instead; this file will be removed in
 * the next release.
 */
#pragma once

#if defined(STACKPICK_WARN_MOVED_HEADERS)
#pragma message( \
    "stackpick/vision/notch_detect_common.hpp moved to vision/notch_cell_geometry.hpp and vision/detail/")
#endif

#include "stackpick/vision/detail/detection_core.hpp"
#include "stackpick/vision/detail/image_utils.hpp"
#include "stackpick/vision/notch_cell_geometry.hpp"
