# The processing every mode shares: decode, U-SURF, the stage, the target plan, the route.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
add_library(microsnap_pipeline STATIC derolled_features.cpp image_decode.cpp pipeline.cpp
  pipeline_params.cpp)
microsnap_expose(microsnap_pipeline app/pipeline)
target_link_libraries(microsnap_pipeline
  PUBLIC microsnap_graph microsnap_place microsnap_features microsnap_limits microsnap_report opencv_imgproc
         opencv_imgcodecs opencv_calib3d
  PRIVATE PkgConfig::TURBOJPEG microsnap_warnings)
