# coral_net: the CORAL-VLAD network (libtorch), its preprocessing and the one-file model format.
# onednn/: the convolutions of inference called on oneDNN directly (docs/net.md).
file(GLOB CORAL_NET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/onednn/*.cpp)
set(CORAL_NET_DEPS coral_core)
if(TARGET coral_elevation)
  list(APPEND CORAL_NET_DEPS coral_elevation)
endif()
coral_add_library(coral_net SOURCES ${CORAL_NET_SOURCES}
                  PUBLIC_DEPS ${CORAL_NET_DEPS} ${TORCH_LIBRARIES} opencv_core opencv_imgproc
                  PRIVATE_DEPS yaml-cpp DNNL::dnnl)
# at::parallel_for is a header template: its `#pragma omp parallel` runs on libtorch's OpenMP
# threads only where the calling code is compiled with OpenMP; without it every chunk runs on the
# calling thread (BevGather, BevPyramid and Int8Range did so until session 26). libgomp, as
# libtorch and oneDNN use it.
find_package(OpenMP REQUIRED)
target_link_libraries(coral_net PRIVATE OpenMP::OpenMP_CXX)
# GCC 12's AVX-512 intrinsic headers pass undefined vectors to their masked builtins, which its
# uninitialised-value warnings report inside the headers wherever a target("avx512...") function
# inlines them (GCC PR 105593, fixed in 13). Int8Linear's kernel is such a function.
set_source_files_properties(Int8Linear.cpp PROPERTIES COMPILE_OPTIONS
                            "-Wno-uninitialized;-Wno-maybe-uninitialized")
