# app/map_file/: view graphs saved to SQLite files and read back (map_file.h), and
# written for other tools (map_export.h).
find_package(SQLite3 REQUIRED)  # Debian: libsqlite3-dev
add_library(microsnap_map_file STATIC map_export.cpp map_file.cpp map_keyframes.cpp)
microsnap_expose(microsnap_map_file app/map_file)
target_link_libraries(microsnap_map_file
  PUBLIC microsnap_graph microsnap_place
  PRIVATE SQLite::SQLite3 microsnap_warnings)
