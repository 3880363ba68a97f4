# coral_server: everything of coral-server but main(), so tests can run a server in-process.
file(GLOB SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
list(FILTER SERVER_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")
# OpenSSL (libcrypto) derives the authenticated GUID prefix of admin subjects (MapAuthorizer.cpp).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
if(SERVER_SOURCES)
  coral_add_library(coral_server SOURCES ${SERVER_SOURCES}
                    PUBLIC_DEPS coral_common coral_idl yaml-cpp spdlog::spdlog Threads::Threads
                                OpenSSL::Crypto)
else()
  add_library(coral_server INTERFACE)
  target_link_libraries(coral_server INTERFACE coral_common coral_idl)
endif()

add_executable(coral-server main.cpp)
target_link_libraries(coral-server PRIVATE coral_server CLI11::CLI11 ${TORCH_LIBRARIES})
coral_set_warnings(coral-server)
