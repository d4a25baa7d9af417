# Enforces the module graph of docs/architecture.md on include/stackpick:
#   cmake -DROOT=<repo> -P cmake/check_include_rules.cmake
# Every header's #include lines are read; a module may include only the modules listed
# for it below (and itself), third-party headers only where allowed, and nothing under
# include/ may print, sleep, read a clock or open a file outside the file readers.
# Prints one line per violation and fails when there is any.
if(NOT ROOT)
  message(FATAL_ERROR "usage: cmake -DROOT=<repo> -P check_include_rules.cmake")
endif()

# Allowed stackpick modules per module (core is allowed everywhere). Keep in step with
# the graph in docs/architecture.md.
set(_allow_core "")
set(_allow_geometry "")
set(_allow_io "")
set(_allow_motion geometry)
set(_allow_kinematics geometry)
set(_allow_servo geometry kinematics)
set(_allow_packing geometry)
set(_allow_tracking geometry)
set(_allow_planning geometry motion kinematics collision packing)
set(_allow_collision geometry kinematics packing)
set(_allow_pick geometry motion kinematics servo packing planning tracking collision)
set(_allow_execution geometry motion kinematics servo packing planning tracking collision pick)
set(_allow_line geometry motion kinematics packing tracking pick)
set(_allow_vision geometry io)
set(_allow_sim geometry packing vision io)
# The umbrella headers (include/stackpick/*.hpp) may include anything; they are checked
# for OpenCV below.

# Third-party headers (#include <x/...> outside the standard library) per module.
set(_thirdparty_any "Eigen/" "unsupported/Eigen/")
set(_thirdparty_vision "opencv2/")
set(_thirdparty_sim "opencv2/")
set(_thirdparty_collision "fcl/")

# sim may use vision's camera model and file reader, never its detectors: the simulator
# must not share code with what it is there to test.
set(_sim_vision_allowed "vision/camera_model.hpp" "vision/camera_file.hpp")

# Headers allowed to open files (the file readers).
set(_file_readers "io/document.hpp" "vision/camera_file.hpp")

file(GLOB_RECURSE _headers RELATIVE "${ROOT}/include/stackpick" "${ROOT}/include/stackpick/*.hpp")
set(_violations 0)
foreach(_h IN LISTS _headers)
  set(_path "${ROOT}/include/stackpick/${_h}")
  string(REGEX MATCH "^[^/]+" _first "${_h}")
  if(_h MATCHES "/")
    set(_module "${_first}")
  else()
    set(_module "umbrella")
  endif()
  file(STRINGS "${_path}" _lines)
  # Forwarding headers kept at old paths name their new home; their includes are the
  # new headers and follow the new modules' rules instead.
  file(READ "${_path}" _text)
  set(_forwarding OFF)
  if(_text MATCHES "Forwarding header")
    set(_forwarding ON)
  endif()
  foreach(_l IN LISTS _lines)
    if(_l MATCHES "^[ \t]*#[ \t]*include[ \t]*[<\"]([^>\"]+)[>\"]")
      set(_inc "${CMAKE_MATCH_1}")
      if(_inc MATCHES "^stackpick/([^/.]+)/")
        set(_dep "${CMAKE_MATCH_1}")
        if(_module STREQUAL "umbrella" OR _dep STREQUAL _module OR _dep STREQUAL "core" OR _forwarding)
          # allowed
        elseif(_dep STREQUAL "detail")
          # allowed
        else()
          list(FIND _allow_${_module} "${_dep}" _idx)
          if(_idx EQUAL -1)
            message("${_h}: includes ${_inc}: module '${_module}' may not depend on '${_dep}'")
            math(EXPR _violations "${_violations} + 1")
          elseif(_module STREQUAL "sim" AND _dep STREQUAL "vision")
            string(REGEX REPLACE "^stackpick/" "" _rel "${_inc}")
            list(FIND _sim_vision_allowed "${_rel}" _idx2)
            if(_idx2 EQUAL -1)
              message("${_h}: includes ${_inc}: sim may use vision's camera model and file reader only")
              math(EXPR _violations "${_violations} + 1")
            endif()
          endif()
        endif()
      elseif(_inc MATCHES "^stackpick/")
        # stackpick/version.hpp, stackpick/core.hpp...: the umbrella of a component.
        if(NOT _module STREQUAL "umbrella" AND NOT _inc STREQUAL "stackpick/version.hpp")
          message("${_h}: includes ${_inc}: module headers include single headers, not umbrellas")
          math(EXPR _violations "${_violations} + 1")
        endif()
      elseif(_inc MATCHES "/" OR _inc MATCHES "^Eigen")
        # A third-party header (the standard library has no '/' in its names).
        set(_ok OFF)
        foreach(_p IN LISTS _thirdparty_any _thirdparty_${_module})
          string(LENGTH "${_p}" _n)
          string(SUBSTRING "${_inc}" 0 ${_n} _head)
          if(_head STREQUAL _p)
            set(_ok ON)
          endif()
        endforeach()
        if(_module STREQUAL "umbrella" AND _inc MATCHES "^opencv2/")
          set(_ok OFF)
        endif()
        if(NOT _ok)
          message("${_h}: includes <${_inc}>: not allowed in module '${_module}'")
          math(EXPR _violations "${_violations} + 1")
        endif()
      endif()
    endif()
  endforeach()
  # Nothing under include/ prints, sleeps or reads a clock; only the readers open files.
  foreach(_bad "std::cout" "std::cerr" "printf(" "puts(" "sleep_for" "sleep_until" "::now()" "std::time(" "std::rand(")
    string(FIND "${_text}" "${_bad}" _pos)
    if(NOT _pos EQUAL -1)
      # snprintf into a caller's buffer is formatting, not printing.
      if(_bad STREQUAL "printf(")
        string(REGEX REPLACE "snprintf\\(" "" _t2 "${_text}")
        string(FIND "${_t2}" "printf(" _pos)
      endif()
      if(NOT _pos EQUAL -1)
        message("${_h}: uses ${_bad}: nothing under include/ prints, sleeps or reads a clock")
        math(EXPR _violations "${_violations} + 1")
      endif()
    endif()
  endforeach()
  list(FIND _file_readers "${_h}" _reader)
  if(_reader EQUAL -1)
    foreach(_bad "std::ifstream" "std::ofstream" "std::fstream" "fopen(" "cv::imread" "cv::imwrite" "cv::FileStorage")
      string(FIND "${_text}" "${_bad}" _pos)
      if(NOT _pos EQUAL -1)
        message("${_h}: uses ${_bad}: only the file readers (${_file_readers}) touch files")
        math(EXPR _violations "${_violations} + 1")
      endif()
    endforeach()
  endif()
endforeach()

list(LENGTH _headers _count)
if(_violations GREATER 0)
  message(FATAL_ERROR "${_violations} include-rule violation(s) in ${_count} headers (docs/architecture.md)")
endif()
message("include rules hold in ${_count} headers")
