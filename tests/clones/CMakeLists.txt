# The x86-64-v4 / v3 copies of the hot loops (common/core/CpuClones.hpp) must compute the
# baseline's numbers: ElevationHash linked with coral_elevation (the copy the loader picks for
# this CPU) against the same sources built with the baseline copy only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_executable(elevation_hash_clones ElevationHash.cpp)
  target_link_libraries(elevation_hash_clones PRIVATE coral_elevation)
  get_target_property(_coral_elevation_sources coral_elevation SOURCES)
  add_executable(elevation_hash_baseline ElevationHash.cpp ${_coral_elevation_sources})
  target_compile_definitions(elevation_hash_baseline PRIVATE "CORAL_CPU_CLONES=")
  # The library's own options (common/elevation/CMakeLists.txt).
  target_compile_options(elevation_hash_baseline PRIVATE -fno-math-errno -fno-trapping-math)
  target_link_libraries(elevation_hash_baseline PRIVATE coral_core coral_dataset Eigen3::Eigen
                        opencv_core opencv_imgproc yaml-cpp)
  foreach(t elevation_hash_clones elevation_hash_baseline)
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR})
  endforeach()
  add_test(NAME CpuClones.ElevationMapAndImagesAsTheBaseline
           COMMAND sh -c "a=$(\"$1\") && b=$(\"$2\") && echo \"clones $a, baseline $b\" && [ \"$a\" = \"$b\" ]"
                   sh $<TARGET_FILE:elevation_hash_clones> $<TARGET_FILE:elevation_hash_baseline>)
  set_tests_properties(CpuClones.ElevationMapAndImagesAsTheBaseline PROPERTIES LABELS unit TIMEOUT 120)
endif()
