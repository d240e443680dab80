# tests/fuzz/: libFuzzer targets (Clang only), built with MICROSNAP_BUILD_FUZZERS=ON.
# Run one on a scratch copy of its seeds, e.g.
#   mkdir -p /tmp/corpus && cp tests/fuzz/corpus/recording_csv/* /tmp/corpus
#   build/tests/fuzz/fuzz_recording_csv -max_total_time=60 /tmp/corpus
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "MICROSNAP_BUILD_FUZZERS needs Clang (libFuzzer); no fuzz targets built")
  return()
endif()

set(MICROSNAP_FUZZ_SANITIZERS address,undefined)

# The libraries that parse what comes from outside (datagrams, recordings, stream items) and
# the glue that takes it to the stage get libFuzzer's coverage instrumentation, since the code
# under test lives there. features/ and graph/ are not instrumented: they compute on images
# that were already checked, the fuzzers' feedback gains little inside them, and the sanitized
# tests that share this tree spend most of their time there.
set(MICROSNAP_FUZZ_COVERED microsnap_net microsnap_recording microsnap_stream microsnap_pipeline
    microsnap_limits)

# microsnap_add_fuzzer(NAME SOURCE LIBS...): a libFuzzer target with ASan and UBSan that links
# only LIBS; those in MICROSNAP_FUZZ_COVERED get coverage instrumentation. The sanitizer
# runtimes come with them, so whatever else links them (the test suite, in a fuzz build)
# still links.
function(microsnap_add_fuzzer name source)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,${MICROSNAP_FUZZ_SANITIZERS}
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,${MICROSNAP_FUZZ_SANITIZERS})
  target_link_libraries(${name} PRIVATE ${ARGN} microsnap_warnings)
  foreach(lib IN LISTS ARGN)
    if(NOT TARGET ${lib})
      continue()
    endif()
    get_target_property(type ${lib} TYPE)
    get_target_property(imported ${lib} IMPORTED)
    if(imported OR NOT type MATCHES "^(STATIC|SHARED|OBJECT)_LIBRARY$"
       OR NOT lib IN_LIST MICROSNAP_FUZZ_COVERED)
      continue()
    endif()
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link,${MICROSNAP_FUZZ_SANITIZERS}
                           -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
    target_link_options(${lib} INTERFACE -fsanitize=${MICROSNAP_FUZZ_SANITIZERS})
  endforeach()
endfunction()

microsnap_add_fuzzer(fuzz_recording_csv fuzz_recording_csv.cpp microsnap_recording)
microsnap_add_fuzzer(fuzz_datagram fuzz_datagram.cpp microsnap_net)
microsnap_add_fuzzer(fuzz_stream fuzz_stream.cpp microsnap_net)
# After the decoders: decoded items into the stream processor and pipeline, and a
# recording's files (yaml, csv, images) through replay.
microsnap_add_fuzzer(fuzz_stream_items fuzz_stream_items.cpp microsnap_stream microsnap_pipeline microsnap_graph
                     microsnap_features microsnap_recording microsnap_limits)
microsnap_add_fuzzer(fuzz_replay fuzz_replay.cpp microsnap_stream microsnap_pipeline microsnap_graph
                     microsnap_features microsnap_recording microsnap_limits)
