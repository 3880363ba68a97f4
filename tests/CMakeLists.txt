# One GoogleTest executable per *_test.cpp. unit/ = fast unit tests; integration/ = real server
# and client processes on loopback; multihost/ = network namespaces (skips where not permitted).
set(CORAL_TEST_DEPS coral_common coral_client coral_idl ${CORAL_TOOL_COMPONENTS})
if(TARGET coral_server)
  list(APPEND CORAL_TEST_DEPS coral_server)
endif()

foreach(area IN ITEMS unit integration multihost)
  file(GLOB TEST_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cpp)
  foreach(file ${TEST_FILES})
    coral_add_test(${file} DEPS ${CORAL_TEST_DEPS} LABELS ${area})
  endforeach()
endforeach()
add_subdirectory(fuzz)
add_subdirectory(clones)

# The short version of scripts/soak (docs/reliability.md): 2 robots for 15 s, 8 robots sending 4
# queries after every frame for 5 s (320 per second, beyond any machine's capacity for the
# shipped network: 8 robots querying once per frame did not overload a fast quiet one), then
# 15 s of recovery, on 40 simulated frames.
set(CORAL_SOAK_SHORT_ENV "CORAL_BIN_DIR=${PROJECT_BINARY_DIR}/bin;CORAL_SOAK_SKIP_SETUP=1;CORAL_SOAK_OUT=${PROJECT_BINARY_DIR}/soak-short;CORAL_SOAK_DOMAIN=69;SOAK_ROBOTS=2;OVERLOAD_ROBOTS=8;OVERLOAD_QUERIES=4;SOAK_FRAMES=40;SOAK_DURATION=15;OVERLOAD_DURATION=5;RECOVERY_DURATION=15")
if(CORAL_SANITIZE)
  # An instrumented server integrates a 120,000-point scan several times slower, so its robots
  # stream at 2 Hz and a query waits up to 5 s for the robot's own scan (the shipped config with
  # a longer queue.sync_wait_ms); the overload phase is still many times its capacity.
  file(READ ${PROJECT_SOURCE_DIR}/configs/server.yaml _coral_server_yaml)
  string(REGEX REPLACE "sync_wait_ms: [0-9]+" "sync_wait_ms: 5000" _coral_soak_yaml "${_coral_server_yaml}")
  if(_coral_soak_yaml STREQUAL _coral_server_yaml)
    message(FATAL_ERROR "configs/server.yaml has no queue.sync_wait_ms for the sanitizer soak-short")
  endif()
  file(WRITE ${PROJECT_BINARY_DIR}/soak-short-sanitizer.yaml "${_coral_soak_yaml}")
  string(APPEND CORAL_SOAK_SHORT_ENV ";SOAK_RATE=2;CORAL_SOAK_CONFIG=${PROJECT_BINARY_DIR}/soak-short-sanitizer.yaml")
endif()
add_test(NAME soak-short COMMAND ${PROJECT_SOURCE_DIR}/scripts/soak)
set_tests_properties(soak-short PROPERTIES LABELS "integration;soak" TIMEOUT 600
  ENVIRONMENT "${CORAL_SOAK_SHORT_ENV}")
