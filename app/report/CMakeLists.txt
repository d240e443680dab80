# Small helpers the reports share (JSON text, medians, stage timers): headers only.
add_library(microsnap_report INTERFACE)
microsnap_expose(microsnap_report app/report)
