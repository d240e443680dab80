# graph/: the view graph, the microsnapshot stage and routing.  features/ types only.
add_library(microsnap_graph STATIC
  bearing_index.cpp
  microsnapshot.cpp
  microsnapshot_params.cpp
  orientation_tracker.cpp
  param_table.cpp
  route.cpp
  view_graph.cpp)
microsnap_expose(microsnap_graph graph)
target_link_libraries(microsnap_graph
  PUBLIC microsnap_features lemon_graph Eigen3::Eigen
  PRIVATE microsnap_warnings)
