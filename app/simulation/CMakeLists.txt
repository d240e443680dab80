# The virtual camera in a panorama, scripts and their motion, a script as
# stream items, and the headless experiment scored against the truth.
add_library(microsnap_simulation STATIC
  experiment.cpp motion.cpp panorama_camera.cpp script.cpp script_items.cpp scripted_camera.cpp
  truth_scorer.cpp)
set_target_properties(microsnap_simulation PROPERTIES UNITY_BUILD ${MICROSNAP_UNITY_BUILD} UNITY_BUILD_BATCH_SIZE 8)
microsnap_expose(microsnap_simulation app/simulation)
target_link_libraries(microsnap_simulation
  PUBLIC microsnap_stream microsnap_pipeline microsnap_map_file opencv_imgproc opencv_imgcodecs
  PRIVATE microsnap_warnings)
