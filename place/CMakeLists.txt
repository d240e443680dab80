# place/: the keyframe memory, visual words and place recognition.  features/ and graph/ only.
add_library(microsnap_place STATIC keyframe_memory.cpp vocabulary.cpp place_recognizer.cpp)
microsnap_expose(microsnap_place place)
target_link_libraries(microsnap_place
  PUBLIC microsnap_graph opencv_core opencv_features2d
  PRIVATE microsnap_warnings)
