# net/: the stream protocol, the Boost.Asio receiver thread, the sender.
# Stands alone: no features/, no graph/.
find_package(Boost 1.74 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Threads REQUIRED)

add_library(microsnap_net STATIC
  address.cpp
  handoff_queue.cpp
  limits.cpp
  protocol.cpp
  reassembler.cpp
  replay_window.cpp
  sequence_gate.cpp
  receiver.cpp
  receiver_core.cpp
  receiver_stats.cpp
  sender.cpp)
target_include_directories(microsnap_net PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(microsnap_net
  PUBLIC Boost::headers Threads::Threads
  PRIVATE OpenSSL::Crypto microsnap_warnings)
