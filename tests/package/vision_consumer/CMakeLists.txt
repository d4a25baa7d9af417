# A downstream project that asks for the vision and sim components (pulls OpenCV).
cmake_minimum_required(VERSION 3.19...3.28)
project(stackpick_vision_consumer LANGUAGES CXX)
find_package(stackpick CONFIG REQUIRED COMPONENTS vision sim)
add_executable(vision_consumer main.cpp)
target_link_libraries(vision_consumer PRIVATE stackpick::vision stackpick::sim)
