# The window's processing thread: a source through a StreamProcessor, snapshots for ui/.
add_library(microsnap_window_session STATIC snapshot_builder.cpp ui_session.cpp window_recording.cpp)
microsnap_expose(microsnap_window_session app/window_session)
target_link_libraries(microsnap_window_session
  PUBLIC microsnap_simulation microsnap_stream microsnap_ui microsnap_net microsnap_map_file
  PRIVATE microsnap_warnings)
