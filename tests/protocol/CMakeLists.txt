# tests/protocol: the host side of the wire protocol.
# Pure logic (no sockets).
cubexr_add_test(test_protocol_units THREADS
  SOURCES test_spsc_queue.cpp test_device_time.cpp test_sequence_tracker.cpp
          test_clock_sync.cpp test_sample_converter.cpp test_text_forms.cpp
  LIBS cubexr_protocol
  LABELS unit)
# Real loopback UDP against a scripted fake device.
cubexr_add_test(test_protocol_link THREADS
  SOURCES fake_device.cpp test_udp_socket.cpp test_discovery.cpp test_device_client.cpp
  LIBS cubexr_protocol
  LABELS integration)
# The `cubexr discover` / `cubexr stream` subcommands, run in-process.
cubexr_add_test(test_protocol_cli THREADS
  SOURCES fake_device.cpp test_cli.cpp
  LIBS cubexr_tools
  LABELS integration)
