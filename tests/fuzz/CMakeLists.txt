# Fuzz harnesses (docs/fuzzing.md). Each <Name>_fuzz.cpp defines LLVMFuzzerTestOneInput. Every
# build links each with ReplayMain.cpp into a regression test over corpus/<Name>/ and
# crashes/<Name>/ (ctest label fuzz-regression); with CORAL_FUZZ (clang) each also becomes the
# libFuzzer program <Name>_fuzz that scripts/fuzz runs. coral-fuzz-seeds writes the seed corpus.
set(FUZZ_DEPS coral_server coral_common coral_idl coral_train ${TORCH_LIBRARIES})

add_executable(coral-fuzz-seeds MakeSeeds.cpp)
target_link_libraries(coral-fuzz-seeds PRIVATE ${FUZZ_DEPS})
coral_set_warnings(coral-fuzz-seeds)

# What each harness links. libtorch's start-up alone takes most of a second a run, so only the
# harnesses that build a network get it: the message harnesses take the server's message checks
# without the rest of coral_server (whose recogniser needs the network).
add_library(coral_fuzz_messages STATIC ${PROJECT_SOURCE_DIR}/server/dds/Convert.cpp
            ${PROJECT_SOURCE_DIR}/server/RequestValidator.cpp ${PROJECT_SOURCE_DIR}/server/MapPathPolicy.cpp)
target_link_libraries(coral_fuzz_messages PUBLIC coral_idl coral_core)
coral_set_warnings(coral_fuzz_messages)
foreach(name IN ITEMS ScanWithPose CameraFrame RecognizeRequest MapRequest)
  set(DEPS_${name} coral_fuzz_messages)
endforeach()
# What the client receives: its reply conversion (client/ReplyConvert.cpp) and MergeReplies.
foreach(name IN ITEMS RecognizeReply MapReply ServerStatus)
  set(DEPS_${name} coral_client)
endforeach()
set(DEPS_PlaceMap coral_map)
set(DEPS_ElevationYaml coral_elevation)

file(GLOB FUZZ_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
foreach(file ${FUZZ_FILES})
  get_filename_component(harness ${file} NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" name ${harness})
  if(NOT DEFINED DEPS_${name})
    set(DEPS_${name} ${FUZZ_DEPS})
  endif()
  add_executable(${name}_replay ReplayMain.cpp ${file})
  target_link_libraries(${name}_replay PRIVATE ${DEPS_${name}})
  coral_set_warnings(${name}_replay)
  set_target_properties(${name}_replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_test(NAME fuzz.${name}
           COMMAND ${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                   ${CMAKE_CURRENT_SOURCE_DIR}/crashes/${name})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz-regression TIMEOUT 60)
  if(CORAL_FUZZ)
    add_executable(${harness} ${file})
    target_link_libraries(${harness} PRIVATE ${DEPS_${name}})
    target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
    coral_set_warnings(${harness})
    set_target_properties(${harness} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  endif()
endforeach()
