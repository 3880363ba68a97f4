# Offline tools. Component libraries in sub-folders (sim/, train/, ...) first, then the `coral`
# executable whose subcommands register themselves (tools/coral/Cmd*.cpp).
set(CORAL_TOOL_COMPONENTS)
foreach(component IN ITEMS sim train)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
    list(APPEND CORAL_TOOL_COMPONENTS coral_${component})
  endif()
endforeach()
set(CORAL_TOOL_COMPONENTS ${CORAL_TOOL_COMPONENTS} PARENT_SCOPE)

file(GLOB CORAL_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/coral/*.cpp)
add_executable(coral ${CORAL_TOOL_SOURCES})
target_link_libraries(coral PRIVATE coral_common ${CORAL_TOOL_COMPONENTS} CLI11::CLI11
                      nlohmann_json::nlohmann_json ${TORCH_LIBRARIES})
coral_set_warnings(coral)
