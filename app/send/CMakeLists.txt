# microsnap-send's sources (script, camera with or without a gyroscope, video, images,
# recording) onto a net::Sender.
add_library(microsnap_send STATIC capture_items.cpp gyro_feed.cpp gyro_items.cpp gyro_lines.cpp
                               iio_gyro.cpp send.cpp)
microsnap_expose(microsnap_send app/send)
target_link_libraries(microsnap_send
  PUBLIC microsnap_simulation microsnap_stream microsnap_recording microsnap_net opencv_imgproc
         opencv_imgcodecs opencv_videoio
  PRIVATE microsnap_warnings)
