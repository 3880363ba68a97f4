# coral_registration: relative pose of a query's elevation image to a place's (coarse yaw and
# x/y by spectra and phase correlation, Gauss-Newton refinement) and the signals that verify it.
file(GLOB REGISTRATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
coral_add_library(coral_registration SOURCES ${REGISTRATION_SOURCES}
                  PUBLIC_DEPS coral_core coral_elevation coral_map Eigen3::Eigen opencv_core
                  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)
