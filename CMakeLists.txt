cmake_minimum_required(VERSION 3.25)
project(microsnap VERSION 0.1.0 LANGUAGES CXX)

# microsnap: a view graph of microsnapshots (upright-SURF features joined by
# rotations). Layers and their one-way dependencies:
#   features  <-  graph  <-  app / ui        net stands alone
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MICROSNAP_WERROR "Treat compiler warnings as errors (CI)" OFF)
option(MICROSNAP_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(MICROSNAP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MICROSNAP_BUILD_BENCHMARKS "Build the Google Benchmark target" ON)
option(MICROSNAP_BUILD_FUZZERS "Build the libFuzzer targets (Clang only)" OFF)
# The two largest targets (the test suite, the commands) compile a few sources
# per translation unit: half their build time (the headers of OpenCV, Boost
# and GoogleTest are parsed once per batch). OFF checks that every source
# compiles alone.
option(MICROSNAP_UNITY_BUILD "Compile the test suite and app/ in batches" ON)

# Warnings for our own targets only (not for third-party headers).
add_library(microsnap_warnings INTERFACE)
target_compile_options(microsnap_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${MICROSNAP_WERROR}>:-Werror>)

if(MICROSNAP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# microsnap_expose(TARGET FOLDER): TARGET, and whatever links it, sees FOLDER's
# headers as "FOLDER/x.h" and no other folder of the tree (each target's
# include directory in the build tree holds a link to its own folder only), so
# including a layer a target does not link fails to compile.
function(microsnap_expose target folder)
  set(dir ${PROJECT_BINARY_DIR}/include/${target})
  # A link left by an earlier layout on the way to the new one is removed (the
  # link only: file(REMOVE) never follows it into the source tree).
  set(path ${dir})
  string(REPLACE "/" ";" parts ${folder})
  foreach(part IN LISTS parts)
    set(path ${path}/${part})
    if(IS_SYMLINK ${path})
      file(REMOVE ${path})
    endif()
  endforeach()
  get_filename_component(parent ${dir}/${folder} DIRECTORY)
  file(MAKE_DIRECTORY ${parent})
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${folder} ${dir}/${folder} SYMBOLIC)
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE ${dir})
  else()
    target_include_directories(${target} PUBLIC ${dir})
  endif()
endfunction()

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d videoio)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(lemon REQUIRED)
add_library(lemon_graph INTERFACE)  # Debian's lemonConfig.cmake defines variables only
target_include_directories(lemon_graph SYSTEM INTERFACE ${LEMON_INCLUDE_DIRS})
target_link_libraries(lemon_graph INTERFACE ${LEMON_LIBRARIES})

add_subdirectory(features)
add_subdirectory(graph)
add_subdirectory(place)
add_subdirectory(net)
add_subdirectory(ui)
add_subdirectory(app)

if(MICROSNAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
