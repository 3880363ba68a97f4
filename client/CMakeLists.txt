# libcoral_client: what a robot links to talk to coral-server.
file(GLOB CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
coral_add_library(coral_client SOURCES ${CLIENT_SOURCES}
                  PUBLIC_DEPS coral_idl coral_core ${PCL_LIBRARIES} ${OpenCV_LIBS} Threads::Threads
                  PRIVATE_DEPS yaml-cpp)
target_include_directories(coral_client PUBLIC ${PCL_INCLUDE_DIRS})

file(GLOB CLIENT_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tool/*.cpp)
add_executable(coral-client ${CLIENT_TOOL_SOURCES})
target_link_libraries(coral-client PRIVATE coral_client coral_common CLI11::CLI11 nlohmann_json::nlohmann_json)
coral_set_warnings(coral-client)

# Example programs: one executable per client/examples/*.cpp.
file(GLOB CLIENT_EXAMPLES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/examples/*.cpp)
foreach(example ${CLIENT_EXAMPLES})
  get_filename_component(name ${example} NAME_WE)
  add_executable(${name} ${example})
  target_link_libraries(${name} PRIVATE coral_client)
  coral_set_warnings(${name})
endforeach()
