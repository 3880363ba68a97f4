coral_add_library(coral_dataset SOURCES Dataset.cpp KittiFiles.cpp RunTableDataset.cpp
                  PUBLIC_DEPS coral_core opencv_core
                  PRIVATE_DEPS opencv_imgcodecs nlohmann_json::nlohmann_json)
