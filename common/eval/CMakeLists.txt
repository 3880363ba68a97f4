coral_add_library(coral_eval SOURCES OpenSet.cpp Protocol.cpp Recall.cpp RecallPlot.cpp ScanContext.cpp
                  PUBLIC_DEPS coral_core coral_map
                  PRIVATE_DEPS PkgConfig::FLANN opencv_core opencv_imgproc opencv_imgcodecs)
