# microsnap-send's sources (script, camera, video, images, recording) onto a net::Sender.
add_library(microsnap_send STATIC send.cpp)
target_include_directories(microsnap_send PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(microsnap_send
  PUBLIC microsnap_simulation microsnap_recording microsnap_net microsnap_options opencv_imgproc
         opencv_imgcodecs opencv_videoio
  PRIVATE microsnap_warnings)
