# The bench and demo commands, and the feature-quality measures the tests share.
add_library(microsnap_bench STATIC
  aliasing_bench.cpp feature_bench.cpp feature_demo.cpp feature_quality.cpp map_bench.cpp net_bench.cpp
  pipeline_bench.cpp pivot_demo.cpp relocalize_bench.cpp route_bench.cpp synthetic_map.cpp ui_bench.cpp)
set_target_properties(microsnap_bench PROPERTIES UNITY_BUILD ${MICROSNAP_UNITY_BUILD} UNITY_BUILD_BATCH_SIZE 8)
microsnap_expose(microsnap_bench app/bench)
target_compile_definitions(microsnap_bench PRIVATE
  MICROSNAP_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
target_link_libraries(microsnap_bench
  PUBLIC microsnap_window_session microsnap_send microsnap_options microsnap_simulation
         microsnap_net microsnap_map_file opencv_features2d opencv_imgproc opencv_imgcodecs
  PRIVATE microsnap_warnings)
