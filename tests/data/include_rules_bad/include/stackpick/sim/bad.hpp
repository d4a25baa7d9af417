// The simulator must not share code with the detectors it is there to test.
#pragma once
#include "stackpick/vision/notch_detector_hw.hpp"
