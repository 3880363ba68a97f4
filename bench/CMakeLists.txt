# Benchmarks: programs that print figures (never timed tests). One executable per bench_*.cpp.
file(GLOB BENCH_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(file ${BENCH_FILES})
  get_filename_component(name ${file} NAME_WE)
  add_executable(${name} ${file})
  target_link_libraries(${name} PRIVATE coral_common coral_idl coral_client ${CORAL_TOOL_COMPONENTS}
                        Threads::Threads)
  coral_set_warnings(${name})
endforeach()
