coral_add_library(coral_core SOURCES Status.cpp Blas.cpp ProgressBar.cpp Subcommands.cpp
                  AtomicFile.cpp Checksum.cpp InputFile.cpp
                  PUBLIC_DEPS Eigen3::Eigen spdlog::spdlog ${CMAKE_DL_LIBS})
