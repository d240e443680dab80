# net/: the stream protocol, the Boost.Asio receiver thread, the sender.
# Stands alone: no features/, no graph/.
find_package(Boost 1.74 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ISAL REQUIRED IMPORTED_TARGET libisal)  # Reed-Solomon parity (fec.h)

# The bounds every parser checks (limits.h) and the bounded reader of the files
# a user names (file_read.h), alone so the recording reader and its fuzz target
# need nothing else of net/.
add_library(microsnap_limits STATIC limits.cpp file_read.cpp)
microsnap_expose(microsnap_limits net)
target_link_libraries(microsnap_limits PRIVATE microsnap_warnings)

add_library(microsnap_net STATIC
  address.cpp
  answer_codec.cpp
  crc32.cpp
  fec.cpp
  handoff_queue.cpp
  key_file.cpp
  link_model.cpp
  link_proxy.cpp
  link_relay.cpp
  protocol.cpp
  rate_control.cpp
  reassembler.cpp
  reject_name.cpp
  replay_window.cpp
  sequence_gate.cpp
  receiver.cpp
  receiver_answers.cpp
  receiver_core.cpp
  receiver_stats.cpp
  sender.cpp
  web_certificate.cpp
  web_server.cpp)
microsnap_expose(microsnap_net net)
target_link_libraries(microsnap_net
  PUBLIC microsnap_limits Boost::headers Threads::Threads
  PRIVATE OpenSSL::SSL OpenSSL::Crypto PkgConfig::ISAL microsnap_warnings)
