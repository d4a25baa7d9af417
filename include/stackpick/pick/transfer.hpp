/**
 * @file
 * @brief Forwarding header, kept for one release: the contents moved to planning/transfer.hpp, planning/blended_transfer.hpp.
 * Include those instead; this file will be removed in the next release.
 */
#pragma once

#if defined(STACKPICK_WARN_MOVED_HEADERS)
#pragma message("stackpick/pick/transfer.hpp moved to planning/transfer.hpp, planning/blended_transfer.hpp")
#endif

#include "stackpick/planning/transfer.hpp"
#include "stackpick/planning/blended_transfer.hpp"
