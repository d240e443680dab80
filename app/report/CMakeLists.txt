# Small helpers the reports share (JSON text, medians, stage timers): headers only.
add_library(microsnap_report INTERFACE)
target_include_directories(microsnap_report INTERFACE ${PROJECT_SOURCE_DIR})
