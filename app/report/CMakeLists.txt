# Small helpers the reports share (JSON text, medians, stage timers): headers only.
add_library(microsnap_report INTERFACE)
find_package(nlohmann_json 3 REQUIRED)
microsnap_expose(microsnap_report app/report)
target_link_libraries(microsnap_report INTERFACE nlohmann_json::nlohmann_json)
