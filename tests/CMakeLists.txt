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
