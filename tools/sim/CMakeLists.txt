# coral_sim: the synthetic town (Embree 3 ray casting, TBB for all cores) and its dataset writer.
find_package(TBB REQUIRED)
file(GLOB CORAL_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
coral_add_library(coral_sim SOURCES ${CORAL_SIM_SOURCES}
                  PUBLIC_DEPS coral_core coral_dataset opencv_core
                  PRIVATE_DEPS embree TBB::tbb opencv_imgproc opencv_imgcodecs
                               nlohmann_json::nlohmann_json)
