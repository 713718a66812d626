# cubexr::protocol — the host side of the wire protocol: sockets, discovery, clock sync, the
# device client and the stream summary shared by the command line tools.
add_library(cubexr_protocol STATIC
  endpoint.cpp
  udp_socket.cpp
  network_interfaces.cpp
  device_time.cpp
  clock_sync.cpp
  core_log.cpp
  sequence_tracker.cpp
  sample_converter.cpp
  latency_window.cpp
  device_id.cpp
  discovery.cpp
  device_client.cpp
  stream_summary.cpp
)
target_include_directories(cubexr_protocol PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_protocol
  PUBLIC cubexr_fw_core spdlog::spdlog JsonCpp::JsonCpp Threads::Threads)
cubexr_warnings(cubexr_protocol)
