# stackpick examples: numbered one-concept programs (NN_name.cpp) and the command-line
# tools in their own folders. Buildable alone against an installed copy.
cmake_minimum_required(VERSION 3.19...3.28)
if(NOT TARGET stackpick::core)
  project(stackpick_examples LANGUAGES CXX)
  enable_testing()
  find_package(stackpick CONFIG REQUIRED OPTIONAL_COMPONENTS vision)
  if(TARGET stackpick::vision)
    set(STACKPICK_HAVE_VISION ON)
  endif()
endif()
include(${CMAKE_CURRENT_LIST_DIR}/../cmake/stackpickTooling.cmake)

# Each NN_name.cpp becomes the program NN_name, run by ctest as a smoke test with no
# arguments in a scratch folder. A file that includes a sim header links stackpick::sim,
# one that includes a vision header stackpick::vision; the others prove they need only
# stackpick::core.
file(GLOB _examples CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/[0-9][0-9]_*.cpp)
foreach(_src IN LISTS _examples)
  get_filename_component(_name ${_src} NAME_WE)
  file(STRINGS ${_src} _uses_vision REGEX "#include [<\"]stackpick/(vision|sim)")
  if(_uses_vision AND NOT STACKPICK_HAVE_VISION)
    continue()
  endif()
  add_executable(${_name} ${_src})
  file(STRINGS ${_src} _uses_sim REGEX "#include [<\"]stackpick/sim")
  if(_uses_sim)
    target_link_libraries(${_name} PRIVATE stackpick::sim)
  elseif(_uses_vision)
    target_link_libraries(${_name} PRIVATE stackpick::vision)
  else()
    target_link_libraries(${_name} PRIVATE stackpick::core)
  endif()
  stackpick_own_target(${_name})
  set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/smoke/${_name})
  file(MAKE_DIRECTORY ${_scratch})
  add_test(NAME "example: ${_name}" COMMAND ${_name} WORKING_DIRECTORY ${_scratch})
  set_tests_properties("example: ${_name}" PROPERTIES LABELS example)
endforeach()

# Command-line tools and the cell simulation live in folders of their own.
file(GLOB _tool_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_dir IN LISTS _tool_dirs)
  if(IS_DIRECTORY ${_dir} AND EXISTS ${_dir}/CMakeLists.txt)
    add_subdirectory(${_dir})
  endif()
endforeach()
