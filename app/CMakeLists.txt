# app/: what wires the layers into the two executables, one library per job,
# each depending only on those listed before it:
#   recording, pipeline  <-  stream  <-  simulation  <-  cli options
#   <-  send, window_session  <-  bench, cli commands  <-  microsnap, microsnap-send

# The EuRoC/ASL recording reader and writer, alone so a fuzz target can link just it.
add_library(microsnap_recording STATIC recording.cpp)
microsnap_expose(microsnap_recording app)
target_link_libraries(microsnap_recording
  PUBLIC opencv_core Eigen3::Eigen
  PRIVATE microsnap_limits microsnap_warnings)

foreach(folder report pipeline stream simulation send window_session bench cli)
  add_subdirectory(${folder})
endforeach()

# Everything above, for the test suite.
add_library(microsnap_app INTERFACE)
target_link_libraries(microsnap_app INTERFACE microsnap_commands microsnap_bench)
