# features/: images in, keypoints and descriptors out.  No threads, no I/O.
add_library(microsnap_features STATIC
  box_filters.cpp
  camera_model.cpp
  descriptor.cpp
  detector.cpp
  hessian_row.cpp
  integral_image.cpp
  usurf.cpp)
microsnap_expose(microsnap_features features)
target_link_libraries(microsnap_features
  PUBLIC opencv_core opencv_features2d
  PRIVATE microsnap_warnings)
