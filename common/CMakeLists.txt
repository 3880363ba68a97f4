# coral_common: the core library, one component library per concept folder so that each can be
# built and tested alone. Components depend only on those listed before them.
add_subdirectory(core)
foreach(component IN ITEMS geometry dataset elevation net map registration eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
    list(APPEND CORAL_COMMON_COMPONENTS coral_${component})
  endif()
endforeach()
add_library(coral_common INTERFACE)
target_link_libraries(coral_common INTERFACE coral_core ${CORAL_COMMON_COMPONENTS})
