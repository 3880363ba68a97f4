# Sanitizer and fuzzing builds, applied to every target defined after this file is included.
#   -DCORAL_SANITIZE=ON                AddressSanitizer + UndefinedBehaviorSanitizer
#   -DCORAL_SANITIZE=address;undefined any list of -fsanitize= names (thread, ...)
#   -DCORAL_FUZZ=ON                    libFuzzer harnesses in tests/fuzz (clang only)
# UB stops the program (-fno-sanitize-recover) so that a test or a fuzz run counts it as a failure.
set(CORAL_SANITIZE OFF CACHE STRING "Sanitizers for every target: ON (address;undefined) or a list")
option(CORAL_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang only)" OFF)

if(CORAL_SANITIZE)
  if(CORAL_SANITIZE STREQUAL "ON" OR CORAL_SANITIZE STREQUAL "1" OR CORAL_SANITIZE STREQUAL "TRUE")
    set(CORAL_SANITIZERS address undefined)
  else()
    set(CORAL_SANITIZERS ${CORAL_SANITIZE})
  endif()
  list(JOIN CORAL_SANITIZERS "," _coral_sanitize_list)
  message(STATUS "CORAL_SANITIZE: -fsanitize=${_coral_sanitize_list}")
  add_compile_options(-fsanitize=${_coral_sanitize_list} -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${_coral_sanitize_list})
  if("undefined" IN_LIST CORAL_SANITIZERS)
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
  if("address" IN_LIST CORAL_SANITIZERS)
    # The runtimes' default options (cmake/sanitizer/SanitizerDefaults.cpp) in every target made
    # after this point, so that every executable, coral-server included, starts with them.
    add_library(coral_sanitizer_defaults OBJECT ${CMAKE_CURRENT_LIST_DIR}/sanitizer/SanitizerDefaults.cpp)
    link_libraries(coral_sanitizer_defaults)
  endif()
endif()

if(CORAL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CORAL_FUZZ needs clang (libFuzzer): configure with "
                        "-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  # Coverage feedback from the whole project, not only from the harness files.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
