# graph/: the view graph, the microsnapshot stage and routing.  features/ types only.
add_library(microsnap_graph STATIC
  bearing_index.cpp
  descriptor_match.cpp
  gyro_calibration.cpp
  match_index.cpp
  microsnapshot.cpp
  microsnapshot_params.cpp
  orientation_tracker.cpp
  param_table.cpp
  route.cpp
  route_tree.cpp
  view_graph.cpp
  vision_rotation.cpp rotation_fusion.cpp clock_offset.cpp)
microsnap_expose(microsnap_graph graph)
find_package(opengv REQUIRED CONFIG)  # Debian: libopengv-dev (rotation-only RANSAC)
target_link_libraries(microsnap_graph
  PUBLIC microsnap_features lemon_graph Eigen3::Eigen
  PRIVATE opengv microsnap_warnings)
