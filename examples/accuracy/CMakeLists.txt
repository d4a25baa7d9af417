# stackpick-accuracy: the held-out accuracy evaluation of the hardware notch pipeline on
# renders no test uses (docs/detection.md quotes its tables).
if(NOT STACKPICK_HAVE_VISION)
  return()
endif()
add_executable(stackpick-accuracy stackpick_accuracy.cpp)
target_link_libraries(stackpick-accuracy PRIVATE stackpick::sim)
stackpick_own_target(stackpick-accuracy)
add_test(NAME "example: stackpick-accuracy --quick" COMMAND stackpick-accuracy --quick)
set_tests_properties("example: stackpick-accuracy --quick" PROPERTIES LABELS example)
