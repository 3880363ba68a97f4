# coral_elevation: elevation map (GEM-style fusion + ray tracing), elevation image, projection
# grid and the ObservationBuilder shared by server, tools and training.
file(GLOB ELEVATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
coral_add_library(coral_elevation SOURCES ${ELEVATION_SOURCES}
                  PUBLIC_DEPS coral_core coral_dataset Eigen3::Eigen opencv_core
                  PRIVATE_DEPS opencv_imgproc yaml-cpp)
# sqrt without the errno branch and if-converted float selects let the per-point loops vectorise.
target_compile_options(coral_elevation PRIVATE -fno-math-errno -fno-trapping-math)
