# DDS types: C++ generated from swarm_msgs.idl by fastddsgen at build time, never committed.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(gen_files ${gen_dir}/swarm_msgs.h ${gen_dir}/swarm_msgs.cxx
              ${gen_dir}/swarm_msgsPubSubTypes.h ${gen_dir}/swarm_msgsPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${gen_files}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND ${FASTDDSGEN} -replace -d ${gen_dir} ${CMAKE_CURRENT_SOURCE_DIR}/swarm_msgs.idl
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/swarm_msgs.idl
  COMMENT "fastddsgen swarm_msgs.idl"
  VERBATIM)

add_library(swarm_idl STATIC ${gen_dir}/swarm_msgs.cxx ${gen_dir}/swarm_msgsPubSubTypes.cxx)
# Generated code is not ours to warn about.
target_include_directories(swarm_idl SYSTEM PUBLIC ${gen_dir})
target_link_libraries(swarm_idl PUBLIC fastrtps fastcdr)
set_target_properties(swarm_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Topic and profile names, QoS loading and the participant every swarm process uses.
# The IDL text itself, built in for recordings (re-read whenever the IDL changes).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/swarm_msgs.idl SWARM_IDL_TEXT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS swarm_msgs.idl)
configure_file(src/idl_text.cpp.in ${gen_dir}/idl_text.cpp @ONLY)

# DDS Security's identity files are checked with OpenSSL (the library Fast DDS's plugins use).
find_package(OpenSSL REQUIRED)
add_library(swarm_dds STATIC src/dds.cpp src/discovery.cpp src/discovery_server.cpp src/raw_type.cpp
            src/participant_ports.cpp
            src/security.cpp ${gen_dir}/idl_text.cpp)
target_include_directories(swarm_dds PUBLIC include)
target_link_libraries(swarm_dds PUBLIC swarm_idl PRIVATE swarm_config OpenSSL::Crypto swarm_warnings)

# Between the flight core's types and the DDS types (the agent's fleet and the bridge).
add_library(swarm_core_msgs STATIC src/core_msgs.cpp)
target_include_directories(swarm_core_msgs PUBLIC include)
target_link_libraries(swarm_core_msgs PUBLIC swarm_idl swarm_firmware PRIVATE swarm_warnings)
