# coral_train: samples and their cache, tuples, lazy quadruplet loss, batches with in-batch
# tuples, the two-stage trainer, checkpoints (`coral train`).
file(GLOB CORAL_TRAIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
coral_add_library(coral_train SOURCES ${CORAL_TRAIN_SOURCES}
                  PUBLIC_DEPS coral_net coral_elevation coral_dataset ${TORCH_LIBRARIES}
                  PRIVATE_DEPS yaml-cpp opencv_imgproc)
