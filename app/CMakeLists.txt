# app/: executables, the virtual panorama camera, command-line options, and
# the feature-quality measures shared by the bench command and the tests.

# The EuRoC/ASL recording reader and writer (recording/README.md).
add_subdirectory(recording)

# What every mode runs on a stream's items: decode, the pipeline, the stream
# processor.  Alone so a fuzz target can link it without the window or the commands.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
add_library(microsnap_stream STATIC image_decode.cpp pipeline.cpp stream_processor.cpp)
target_include_directories(microsnap_stream PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(microsnap_stream
  PUBLIC microsnap_recording microsnap_graph microsnap_features microsnap_limits opencv_imgproc
         opencv_imgcodecs opencv_calib3d
  PRIVATE PkgConfig::TURBOJPEG microsnap_warnings)

add_library(microsnap_app STATIC
  cli.cpp
  feature_bench.cpp
  feature_demo.cpp
  feature_quality.cpp
  experiment.cpp
  stream_options.cpp
  live_command.cpp
  replay_command.cpp
  headless_command.cpp
  pipeline_bench.cpp
  pivot_demo.cpp
  motion.cpp
  net_bench.cpp
  panorama_camera.cpp
  script.cpp
  scripted_camera.cpp
  send.cpp
  send_command.cpp
  ui_bench.cpp
  item_source.cpp
  snapshot_builder.cpp
  stream_recorder.cpp
  ui_session.cpp
  window_recording.cpp
  usurf_options.cpp)
set_target_properties(microsnap_app PROPERTIES UNITY_BUILD ${MICROSNAP_UNITY_BUILD} UNITY_BUILD_BATCH_SIZE 8)
target_include_directories(microsnap_app PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(microsnap_app PRIVATE
  MICROSNAP_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
target_link_libraries(microsnap_app
  PUBLIC microsnap_stream microsnap_recording microsnap_net microsnap_ui microsnap_features microsnap_graph opencv_imgproc opencv_imgcodecs opencv_features2d opencv_calib3d opencv_videoio
  PRIVATE microsnap_warnings)

add_executable(microsnap main.cpp)
target_link_libraries(microsnap PRIVATE microsnap_app microsnap_warnings)

add_executable(microsnap-send send_main.cpp)
target_link_libraries(microsnap-send PRIVATE microsnap_app microsnap_warnings)
