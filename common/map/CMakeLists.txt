coral_add_library(coral_map SOURCES InvertedFile.cpp PlaceIndex.cpp PlaceMap.cpp PlaceStore.cpp
                  SyntheticRoute.cpp
                  PUBLIC_DEPS coral_core PRIVATE_DEPS PkgConfig::FLANN)
