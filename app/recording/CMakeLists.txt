# app/recording/: the EuRoC/ASL recording reader and writer, alone so a fuzz target can link just it.
find_package(yaml-cpp REQUIRED)  # Debian: libyaml-cpp-dev
add_library(microsnap_recording STATIC csv.cpp yaml_reader.cpp sensor_yaml.cpp reader.cpp writer.cpp)
microsnap_expose(microsnap_recording app/recording)
target_link_libraries(microsnap_recording
  PUBLIC opencv_core Eigen3::Eigen
  PRIVATE microsnap_limits yaml-cpp microsnap_warnings)
