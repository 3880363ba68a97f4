# Fuzz harnesses (docs/fuzzing.md). Each <Name>_fuzz.cpp defines LLVMFuzzerTestOneInput. Every
# build links each with ReplayMain.cpp into a regression test over corpus/<Name>/ and
# crashes/<Name>/ (ctest label fuzz-regression); with CORAL_FUZZ (clang) each also becomes the
# libFuzzer program <Name>_fuzz that scripts/fuzz runs. coral-fuzz-seeds writes the seed corpus.
set(FUZZ_DEPS coral_server coral_common coral_idl coral_train ${TORCH_LIBRARIES})

add_executable(coral-fuzz-seeds MakeSeeds.cpp)
target_link_libraries(coral-fuzz-seeds PRIVATE ${FUZZ_DEPS})
coral_set_warnings(coral-fuzz-seeds)

file(GLOB FUZZ_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
foreach(file ${FUZZ_FILES})
  get_filename_component(harness ${file} NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" name ${harness})
  add_executable(${name}_replay ReplayMain.cpp ${file})
  target_link_libraries(${name}_replay PRIVATE ${FUZZ_DEPS})
  coral_set_warnings(${name}_replay)
  set_target_properties(${name}_replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_test(NAME fuzz.${name}
           COMMAND ${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                   ${CMAKE_CURRENT_SOURCE_DIR}/crashes/${name})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz-regression TIMEOUT 60)
  if(CORAL_FUZZ)
    add_executable(${harness} ${file})
    target_link_libraries(${harness} PRIVATE ${FUZZ_DEPS})
    target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
    coral_set_warnings(${harness})
    set_target_properties(${harness} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  endif()
endforeach()
