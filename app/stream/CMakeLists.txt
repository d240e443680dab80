# Stream items in, the pipeline, JSON lines out; a recording as stream items, and items to a recording.
add_library(microsnap_stream STATIC frame_json.cpp item_source.cpp queue_items.cpp session_rule.cpp
            stream_processor.cpp stream_recorder.cpp)
microsnap_expose(microsnap_stream app/stream)
target_link_libraries(microsnap_stream
  PUBLIC microsnap_pipeline microsnap_recording microsnap_report microsnap_limits
  PRIVATE microsnap_warnings)
