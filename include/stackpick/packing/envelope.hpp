/**
 * @file
 * @brief The envelope and stack dimensions shared by picking and packing
 * (docs/cell-model.md, "Envelopes and notches"; thesis chapters 3 and 4).
 */
#pragma once

#include <cmath>

#include "stackpick/core/check.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/core/error.hpp"

namespace stackpick {

/**
 * @brief Dimensions of one envelope and of the notch that ends a stack.
 *
 * Envelopes stand upright on their long edge, face to face along the belt (+y_W).
 * The notch is the upstream-most envelope of a stack, shifted sideways by
 * @ref notch_offset toward the robot.
 */
template <typename Scalar_>
struct EnvelopeGeometry {
  using Scalar = Scalar_;
  Scalar width = Scalar(0.241);         ///< m, across the belt (x_W); cell model
  Scalar height = Scalar(0.105);        ///< m, standing height (z_W); cell model
  Scalar thickness = Scalar(0.000775);  ///< m, along the belt (y_W) when standing on the belt; cell model
  Scalar notch_offset = Scalar(0.015);  ///< m, l_notch: how far the notch sticks out (thesis ch. 5, step 12)
  int envelopes_per_stack = 200;        ///< N, thesis 6.3.1 ("200 envelopes are packaged each time")

  /// Nominal stack thickness along the belt, N · thickness (0.155 m by default).
  Scalar stack_thickness() const { return Scalar(envelopes_per_stack) * thickness; }
};

STACKPICK_DOUBLE_ALIAS(EnvelopeGeometry);

/**
 * @brief Checks every dimension: finite, positive, and a notch narrower than half an
 * envelope (the slice of step 10 travels width/2 − l_notch, which must be positive).
 * @throws InvalidArgument naming the field, e.g. "envelope.width".
 */
template <typename Scalar>
void validate(const EnvelopeGeometry<Scalar>& e) {
  stackpick::check_positive(e.width, "envelope.width");
  stackpick::check_positive(e.height, "envelope.height");
  stackpick::check_positive(e.thickness, "envelope.thickness");
  stackpick::check_positive(e.notch_offset, "envelope.notch_offset");
  STACKPICK_CHECK(e.notch_offset < e.width / Scalar(2), "envelope.notch_offset",
                  "must be less than half the envelope width (the slice distance width/2 - l_notch)");
  STACKPICK_CHECK(e.envelopes_per_stack > 0, "envelope.envelopes_per_stack", "must be > 0");
}

}  // namespace stackpick
