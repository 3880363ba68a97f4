# Warnings and common settings, set once for every project target.
function(coral_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
endfunction()

# A library made of every .cpp under the calling folder (non-recursive glob of the listed dirs).
# Usage: coral_add_library(name SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
function(coral_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  coral_set_warnings(${name})
endfunction()

# One GoogleTest executable per test file: tests/<area>/<Name>_test.cpp -> <Name>_test.
function(coral_add_test file)
  cmake_parse_arguments(ARG "" "" "DEPS;LABELS" ${ARGN})
  get_filename_component(name ${file} NAME_WE)
  # tests/support/CrashTrace.cpp: a fatal signal prints a backtrace (named frames: the
  # executable's own symbols are exported).
  add_executable(${name} ${file} ${PROJECT_SOURCE_DIR}/tests/support/CrashTrace.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main Threads::Threads)
  coral_set_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests
                                           ENABLE_EXPORTS ON)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}"
                       ENVIRONMENT "CORAL_BIN_DIR=${PROJECT_BINARY_DIR}/bin")
endfunction()
