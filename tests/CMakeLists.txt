# tests/: GoogleTest suites under CTest, plus end-to-end runs of the commands.
find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per layer, each linking only its layer's library: a test of
# features/ cannot lean on graph/ or app/, and a layer's tests build alone.
add_library(microsnap_test_images STATIC test_images.cpp)
target_include_directories(microsnap_test_images PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(microsnap_test_images PUBLIC opencv_core opencv_imgcodecs PRIVATE microsnap_warnings)
target_compile_definitions(microsnap_test_images PRIVATE
  MICROSNAP_TEST_PANORAMA="${PROJECT_SOURCE_DIR}/assets/pannellum/examplepano_4096x2048.jpg")

# microsnap_layer_tests(LAYER LIBS...): tests/LAYER/*.cpp as microsnap_LAYER_tests.
function(microsnap_layer_tests layer)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp)
  set(target microsnap_${layer}_tests)
  add_executable(${target} ${sources})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE ${ARGN} GTest::gtest_main microsnap_warnings)
  target_compile_definitions(${target} PRIVATE
    MICROSNAP_TEST_PANORAMA="${PROJECT_SOURCE_DIR}/assets/pannellum/examplepano_4096x2048.jpg"
    MICROSNAP_TEST_EUROC="${PROJECT_SOURCE_DIR}/assets/euroc_v1_01_excerpt"
    MICROSNAP_TEST_SCRIPTS="${CMAKE_CURRENT_SOURCE_DIR}/scripts"
    MICROSNAP_TEST_DOCS="${PROJECT_SOURCE_DIR}/docs"
    MICROSNAP_TEST_ASSETS="${PROJECT_SOURCE_DIR}/assets")
  set_target_properties(${target} PROPERTIES UNITY_BUILD ${MICROSNAP_UNITY_BUILD} UNITY_BUILD_BATCH_SIZE 8)
  # One CTest test per GoogleTest suite, not per case: a process of these
  # executables takes 0.3 s to start in Release and 0.7 s under the
  # sanitizers (OpenCV's ~250 shared libraries), which, case by case, was most
  # of the sanitized tests' time.  The suites are read from the sources'
  # TEST(Suite, ...) lines; a last test runs every case in none of them (none,
  # unless a case is written so that the line is not read), so no case is
  # left out unseen.
  set(suites)
  foreach(source IN LISTS sources)
    file(STRINGS ${source} lines REGEX "^TEST(_F|_P)?\\( *[A-Za-z0-9_]+ *,")
    foreach(line IN LISTS lines)
      string(REGEX REPLACE "^TEST(_F|_P)?\\( *([A-Za-z0-9_]+).*" "\\2" suite "${line}")
      list(APPEND suites ${suite})
    endforeach()
  endforeach()
  list(REMOVE_DUPLICATES suites)
  set(all)
  foreach(suite IN LISTS suites)
    # A parameterised suite's cases are Instantiation/Suite.Case/N.
    add_test(NAME ${suite} COMMAND ${target} --gtest_filter=${suite}.*:*/${suite}.*)
    string(APPEND all ":${suite}.*:*/${suite}.*")
  endforeach()
  string(SUBSTRING "${all}" 1 -1 all)
  add_test(NAME ${layer}.cases_in_no_suite_above COMMAND ${target} --gtest_filter=-${all})
endfunction()

microsnap_layer_tests(features microsnap_features microsnap_test_images)
microsnap_layer_tests(graph microsnap_graph)
microsnap_layer_tests(place microsnap_place)
microsnap_layer_tests(net microsnap_net microsnap_limits)
microsnap_layer_tests(ui microsnap_ui)
microsnap_layer_tests(eval microsnap_eval opencv_imgcodecs)
microsnap_layer_tests(window_session microsnap_window_session)  # the Benchmark panel's runs
find_package(SQLite3 REQUIRED)  # the map file tests damage maps as hostile files would
microsnap_layer_tests(app microsnap_app microsnap_net microsnap_test_images SQLite::SQLite3)

# The commands as a user runs them.
add_test(NAME cli.demo_writes_png
  COMMAND microsnap demo features --views 2 --out ${CMAKE_CURRENT_BINARY_DIR}/demo.png)
set_tests_properties(cli.demo_writes_png PROPERTIES
  PASS_REGULAR_EXPRESSION "wrote .*demo.png \\(1280x480")
add_test(NAME cli.bench_net_refuses_a_link_no_network_is
  COMMAND sh -c "$<TARGET_FILE:microsnap> bench net --seconds 1 --link loss=95%; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(cli.bench_net_refuses_a_link_no_network_is PROPERTIES
  PASS_REGULAR_EXPRESSION "--link: link spec: loss must be in 0..90%, got '95%'")
add_test(NAME cli.bench_prints_json COMMAND microsnap bench features --views 3)
set_tests_properties(cli.bench_prints_json PROPERTIES
  PASS_REGULAR_EXPRESSION "^{\"panorama\": .*\"usurf\": {.*\"repeatability\": [0-9.]+.*\"orb\": {")
add_test(NAME cli.bad_option_is_named COMMAND microsnap bench features --views many)
set_tests_properties(cli.bad_option_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "--views expects a whole number in 2..10000, got 'many'")
# bench aliasing with nothing to test, or nowhere to keep it: exit 2 naming why.
add_test(NAME cli.bench_aliasing_needs_a_panorama
  COMMAND sh -c "$<TARGET_FILE:microsnap> bench aliasing --panorama ,; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(cli.bench_aliasing_needs_a_panorama PROPERTIES
  PASS_REGULAR_EXPRESSION "--panorama names no file, got ','")
add_test(NAME cli.bench_aliasing_keep_folder_that_cannot_be_made
  COMMAND sh -c "$<TARGET_FILE:microsnap> bench aliasing --keep /proc/no/such; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(cli.bench_aliasing_keep_folder_that_cannot_be_made PROPERTIES
  PASS_REGULAR_EXPRESSION "--keep /proc/no/such: cannot be made")
add_test(NAME cli.help_lists_the_parameters COMMAND microsnap help params)
set_tests_properties(cli.help_lists_the_parameters PROPERTIES
  PASS_REGULAR_EXPRESSION "persistenceFrames +a whole number in \\[1, 100\\] frames \\(3\\)")
add_test(NAME cli.missing_panorama_is_named
  COMMAND microsnap demo features --panorama ${CMAKE_CURRENT_BINARY_DIR}/no-such-file.jpg)
set_tests_properties(cli.missing_panorama_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "cannot read panorama image '.*no-such-file.jpg'")

# microsnap eval on the bundled corridor subset (7 queries, 7 references):
# the report's counts and figures, the same in --out.  The exit status is
# printed and matched (PASS_REGULAR_EXPRESSION alone ignores it).
set(eval_set ${PROJECT_SOURCE_DIR}/assets/vprbench_corridor_7)
set(eval_dir ${CMAKE_CURRENT_BINARY_DIR}/eval)
add_test(NAME eval.bundled_subset_whole_image
  COMMAND sh -c "rm -f ${eval_dir}-whole.json && $<TARGET_FILE:microsnap> eval ${eval_set} --method whole-image --out ${eval_dir}-whole.json >/dev/null; echo exit=$?; cat ${eval_dir}-whole.json")
set_tests_properties(eval.bundled_subset_whole_image PROPERTIES PASS_REGULAR_EXPRESSION
  "whole-image on [^\n]*: 7 queries, 7 references: WTA 0.857143, Recall@1 0.857143, Recall@5 1, AUC [0-9.]+, A [0-9.]+, MCL [0-9.]+, [0-9.e-]+ ms per query \\(median\\)\nexit=0\n{\"command\":\"eval\",\"set\":\"[^\"]*vprbench_corridor_7\",\"method\":\"whole-image\",.*\"references\":7,\"queries\":7,\"queries_with_a_correct_reference\":7,\"wta_accuracy\":0.857142857142857[0-9]*,\"recall_at_1\":0.857142857142857[0-9]*,\"recall_at_5\":1.0,.*\"features_per_reference_median\":null,\"pr_curve\":\\[{\"threshold\":[0-9.]+,\"precision\":1.0,\"recall\":0.14285714285714[0-9]*},")
add_test(NAME eval.bundled_subset_usurf
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${eval_set}; echo exit=$?")
set_tests_properties(eval.bundled_subset_usurf PROPERTIES PASS_REGULAR_EXPRESSION
  "\"method\":\"usurf\",.*\"wta_accuracy\":0.714285714285714[0-9]*,\"recall_at_1\":0.714285714285714[0-9]*,\"recall_at_5\":1.0,.*\"pr_auc\":[0-9.]+,.*\"aliasing_a\":0.[0-9]+,\"aliasing_a_off_diagonal\":0.[0-9]+,.*\"features_per_reference_median\":110.0,\"pr_curve\":.*exit=0")
# The words and verification (bow): on the subset alone, and with sequences of 5.
add_test(NAME eval.bundled_subset_bow
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${eval_set} --method bow >/dev/null; $<TARGET_FILE:microsnap> eval ${eval_set} --method bow --sequence 5 >/dev/null; echo exit=$?")
set_tests_properties(eval.bundled_subset_bow PROPERTIES PASS_REGULAR_EXPRESSION
  "^bow on [^\n]*: 7 queries, 7 references: WTA 0.714286, Recall@1 0.714286, Recall@5 1, [^\n]*\nbow \\(sequences of 5\\) on [^\n]*: 7 queries, 7 references: WTA 1, Recall@1 1, Recall@5 1, [^\n]*\nexit=0\n$")
# Bad sets and options: exit 2, the file (and line) named, no report.
add_test(NAME eval.missing_set_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${eval_dir}-none; echo exit=$?")
set_tests_properties(eval.missing_set_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: [^\n]*eval-none: no such folder\nexit=2\n$")
add_test(NAME eval.missing_query_folder_is_named
  COMMAND sh -c "rm -rf ${eval_dir}-noquery && mkdir -p ${eval_dir}-noquery && cp -r ${eval_set}/ref ${eval_set}/ground_truth.csv ${eval_dir}-noquery/ && $<TARGET_FILE:microsnap> eval ${eval_dir}-noquery; echo exit=$?")
set_tests_properties(eval.missing_query_folder_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: [^\n]*eval-noquery/query: no such folder\nexit=2\n$")
add_test(NAME eval.reference_out_of_range_is_named_by_line
  COMMAND sh -c "rm -rf ${eval_dir}-range && mkdir -p ${eval_dir}-range && cp -r ${eval_set}/ref ${eval_set}/query ${eval_dir}-range/ && printf 'query_index,matching_reference_indices\\n0,0 1\\n1,0 7\\n' > ${eval_dir}-range/ground_truth.csv && $<TARGET_FILE:microsnap> eval ${eval_dir}-range; echo exit=$?")
set_tests_properties(eval.reference_out_of_range_is_named_by_line PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: [^\n]*eval-range/ground_truth.csv:3: reference index 7 is out of range 0..6 \\(7 images\\)\nexit=2\n$")
add_test(NAME eval.query_index_not_a_number_is_named_by_line
  COMMAND sh -c "rm -rf ${eval_dir}-nan && mkdir -p ${eval_dir}-nan && cp -r ${eval_set}/ref ${eval_set}/query ${eval_dir}-nan/ && printf 'query_index,matching_reference_indices\\nfirst,0 1\\n' > ${eval_dir}-nan/ground_truth.csv && $<TARGET_FILE:microsnap> eval ${eval_dir}-nan; echo exit=$?")
set_tests_properties(eval.query_index_not_a_number_is_named_by_line PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: [^\n]*eval-nan/ground_truth.csv:2: query index 'first' is not a whole number\nexit=2\n$")
add_test(NAME eval.unreadable_image_is_named
  COMMAND sh -c "rm -rf ${eval_dir}-image && mkdir -p ${eval_dir}-image && cp -r ${eval_set}/ref ${eval_set}/query ${eval_set}/ground_truth.csv ${eval_dir}-image/ && chmod u+w ${eval_dir}-image/ref/* && echo 'not a JPEG' > ${eval_dir}-image/ref/0000003.jpg && $<TARGET_FILE:microsnap> eval ${eval_dir}-image; echo exit=$?")
set_tests_properties(eval.unreadable_image_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: [^\n]*eval-image/ref/0000003.jpg: not a readable image\nexit=2\n$")
add_test(NAME eval.needs_a_set
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval --method orb; echo exit=$?")
set_tests_properties(eval.needs_a_set PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: expected a set folder \\(ref/ \\+ query/, summer/ \\+ winter/, panorama_set.json, or a EuRoC or TUM recording with ground truth: docs/EVAL.md\\), e.g. assets/vprbench_corridor_7\n.*exit=2\n$")
add_test(NAME eval.unknown_method_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${eval_set} --method sift; echo exit=$?")
set_tests_properties(eval.unknown_method_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: --method expects usurf\\|orb\\|whole-image\\|bow, got 'sift'\n.*exit=2\n$")
add_test(NAME eval.out_that_cannot_be_written_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${eval_set} --method whole-image --out /proc/no/such.json >/dev/null; echo exit=$?")
set_tests_properties(eval.out_that_cannot_be_written_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: --out: cannot write '/proc/no/such.json'\nexit=2\n$")
# --plots: three PNGs that decode (png_check: their size, not blank), named in
# the report; a folder that cannot be made refused before evaluating.
# --progress: plain lines on stderr, which is no terminal here (else silent).
if(NOT MICROSNAP_SANITIZE)  # png_check is built with the window tests, below
  add_test(NAME eval.plots_writes_three_pngs
    COMMAND sh -c "rm -rf ${eval_dir}-plots && $<TARGET_FILE:microsnap> eval ${eval_set} --method whole-image --plots ${eval_dir}-plots >${eval_dir}-plots.json 2>/dev/null; echo exit=$?; c=$<TARGET_FILE:png_check>; d=${eval_dir}-plots; $c $d/pr_curve.png 800 600 >/dev/null && echo decoded pr_curve; $c $d/similarity.png 600 466 >/dev/null && echo decoded similarity; $c $d/accuracy_along_route.png 1000 600 >/dev/null && echo decoded accuracy_along_route; cat ${eval_dir}-plots.json")
  set_tests_properties(eval.plots_writes_three_pngs PROPERTIES PASS_REGULAR_EXPRESSION
    "^exit=0\ndecoded pr_curve\ndecoded similarity\ndecoded accuracy_along_route\n{\"command\":\"eval\",.*,\"plots\":{\"pr_curve\":\"[^\"]*eval-plots/pr_curve.png\",\"similarity\":\"[^\"]*eval-plots/similarity.png\",\"accuracy_along_route\":\"[^\"]*eval-plots/accuracy_along_route.png\"}")
endif()
add_test(NAME eval.plots_folder_that_cannot_be_made_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${eval_set} --method whole-image --plots /proc/x >/dev/null; echo exit=$?")
set_tests_properties(eval.plots_folder_that_cannot_be_made_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: --plots: cannot make the plot folder '/proc/x': [^\n]+\nexit=2\n$")
# On 100 queries, a line per tenth of a phase (and its first image), no more.
add_test(NAME eval.progress_prints_a_line_per_tenth
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${PROJECT_SOURCE_DIR}/assets/nordland_summer_winter_100 --method whole-image --progress >/dev/null; echo exit=$?")
set_tests_properties(eval.progress_prints_a_line_per_tenth PROPERTIES PASS_REGULAR_EXPRESSION
  "^eval: references 100/100\neval: queries 1/100\neval: queries 10/100\neval: queries 20/100\neval: queries 30/100\neval: queries 40/100\neval: queries 50/100\neval: queries 60/100\neval: queries 70/100\neval: queries 80/100\neval: queries 90/100\neval: queries 100/100\neval: aliasing 1/100\n")
# The window's --benchmark options, refused before a window opens.
add_test(NAME eval.benchmark_method_goes_with_benchmark
  COMMAND sh -c "$<TARGET_FILE:microsnap> headless ${PROJECT_SOURCE_DIR}/assets/scripts/pivot.msnap --ui --benchmark-method orb; echo exit=$?")
set_tests_properties(eval.benchmark_method_goes_with_benchmark PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: --benchmark-method goes with --benchmark\n.*exit=2\n$")
add_test(NAME eval.benchmark_needs_a_set
  COMMAND sh -c "$<TARGET_FILE:microsnap> headless ${PROJECT_SOURCE_DIR}/assets/scripts/pivot.msnap --ui --benchmark ''; echo exit=$?")
set_tests_properties(eval.benchmark_needs_a_set PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: --benchmark expects a set folder, e.g. assets/vprbench_corridor_7\n.*exit=2\n$")
add_test(NAME eval.progress_prints_lines
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${eval_set} --method whole-image --progress >/dev/null; echo exit=$?")
set_tests_properties(eval.progress_prints_lines PROPERTIES PASS_REGULAR_EXPRESSION
  "^eval: references 7/7\n(eval: queries [1-6]/7\n)*eval: queries 7/7\n(eval: aliasing [1-6]/7\n)*eval: aliasing 7/7\nwhole-image on [^\n]*\nexit=0\n$")
# microsnap eval on the other layouts (docs/EVAL.md, "Layouts"): each bundled
# set in one command, with its figures (whole-image is exact and fast), and
# the refusals of a folder that holds no layout, or two, or a broken one.
set(nordland_set ${PROJECT_SOURCE_DIR}/assets/nordland_summer_winter_100)
set(panorama_sets ${PROJECT_SOURCE_DIR}/assets/panorama_sets)
add_test(NAME eval.nordland_subset_whole_image
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${nordland_set} --method whole-image --out ${eval_dir}-nordland.json >/dev/null; echo exit=$?; cat ${eval_dir}-nordland.json")
set_tests_properties(eval.nordland_subset_whole_image PROPERTIES PASS_REGULAR_EXPRESSION
  "whole-image on [^\n]*nordland_summer_winter_100: 100 queries, 100 references: WTA 0.33, Recall@1 0.33, Recall@5 0.61, [^\n]*\nexit=0\n{\"command\":\"eval\",[^\n]*\"queries_with_a_correct_reference\":100,[^\n]*\"layout\":\"nordland\",")
add_test(NAME eval.nordland_subset_sequence_10
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${nordland_set} --method whole-image --sequence 10 >/dev/null; echo exit=$?")
set_tests_properties(eval.nordland_subset_sequence_10 PROPERTIES PASS_REGULAR_EXPRESSION
  "whole-image \\(sequences of 10\\) on [^\n]*: 100 queries, 100 references: WTA 0.97, Recall@1 0.97, Recall@5 0.98, [^\n]*\nexit=0\n$")
add_test(NAME eval.nordland_subset_usurf
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${nordland_set} >/dev/null; echo exit=$?")
set_tests_properties(eval.nordland_subset_usurf PROPERTIES PASS_REGULAR_EXPRESSION
  "usurf on [^\n]*: 100 queries, 100 references: WTA 0.02, [^\n]*\nexit=0\n$")
add_test(NAME eval.panorama_pannellum_whole_image
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${panorama_sets}/pannellum_10deg --method whole-image --out ${eval_dir}-pannellum.json >/dev/null; echo exit=$?; cat ${eval_dir}-pannellum.json")
set_tests_properties(eval.panorama_pannellum_whole_image PROPERTIES PASS_REGULAR_EXPRESSION
  "whole-image on [^\n]*pannellum_10deg: 36 queries, 36 references: WTA 1, Recall@1 1, Recall@5 1, [^\n]*\nexit=0\n{[^\n]*\"references\":36,\"queries\":36,\"queries_with_a_correct_reference\":36,\"wta_accuracy\":1.0,\"recall_at_1\":1.0,\"recall_at_5\":1.0,\"layout\":\"panorama\",[^\n]*\"extent\":360.0,\"extent_unit\":\"deg\",")
add_test(NAME eval.panorama_aliased_whole_image
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${panorama_sets}/aliased_10deg --method whole-image >/dev/null; echo exit=$?")
set_tests_properties(eval.panorama_aliased_whole_image PROPERTIES PASS_REGULAR_EXPRESSION
  "whole-image on [^\n]*aliased_10deg: 36 queries, 36 references: WTA 0.888889, Recall@1 0.888889, Recall@5 1, [^\n]*\nexit=0\n$")
add_test(NAME eval.panorama_studio_random_whole_image
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${panorama_sets}/studio_random --method whole-image >/dev/null; echo exit=$?")
set_tests_properties(eval.panorama_studio_random_whole_image PROPERTIES PASS_REGULAR_EXPRESSION
  "whole-image on [^\n]*studio_random: 36 queries, 36 references: WTA 0.888889, Recall@1 0.888889, Recall@5 1, [^\n]*\nexit=0\n$")
add_test(NAME eval.euroc_excerpt_without_ground_truth_is_refused
  COMMAND sh -c "$<TARGET_FILE:microsnap> eval ${PROJECT_SOURCE_DIR}/assets/euroc_v1_01_excerpt; echo exit=$?")
set_tests_properties(eval.euroc_excerpt_without_ground_truth_is_refused PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: [^\n]*euroc_v1_01_excerpt: a EuRoC recording without ground truth \\([^\n]*/mav0/state_groundtruth_estimate0/data.csv\\): where its frames were taken is not known\nexit=2\n$")
add_test(NAME eval.folder_without_a_layout_lists_what_was_looked_for
  COMMAND sh -c "rm -rf ${eval_dir}-nolayout && mkdir -p ${eval_dir}-nolayout && $<TARGET_FILE:microsnap> eval ${eval_dir}-nolayout; echo exit=$?")
set_tests_properties(eval.folder_without_a_layout_lists_what_was_looked_for PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: [^\n]*eval-nolayout: holds no set; looked for ref/ or query/ or ground_truth.csv \\(ref/query \\(VPR-Bench\\)\\); summer/ or winter/ \\(Nordland\\); panorama_set.json \\(panorama\\); [^\n]*rgb.txt or groundtruth.txt \\(TUM RGB-D\\) \\(docs/EVAL.md\\)\nexit=2\n$")
add_test(NAME eval.folder_with_two_layouts_is_refused
  COMMAND sh -c "rm -rf ${eval_dir}-two && mkdir -p ${eval_dir}-two && cp -r ${eval_set}/ref ${eval_set}/query ${eval_set}/ground_truth.csv ${nordland_set}/summer ${eval_dir}-two/ && $<TARGET_FILE:microsnap> eval ${eval_dir}-two; echo exit=$?")
set_tests_properties(eval.folder_with_two_layouts_is_refused PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: [^\n]*eval-two: holds more than one layout: ref/ \\(ref/query \\(VPR-Bench\\)\\), summer/ \\(Nordland\\); a set folder holds one \\(docs/EVAL.md\\)\nexit=2\n$")
add_test(NAME eval.nordland_name_in_one_season_is_named
  COMMAND sh -c "rm -rf ${eval_dir}-season && mkdir -p ${eval_dir}-season && cp -r ${nordland_set}/summer ${nordland_set}/winter ${eval_dir}-season/ && chmod -R u+w ${eval_dir}-season && rm ${eval_dir}-season/winter/images-00500.png && $<TARGET_FILE:microsnap> eval ${eval_dir}-season; echo exit=$?")
set_tests_properties(eval.nordland_name_in_one_season_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: [^\n]*eval-season/summer/images-00500.png: no winter/images-00500.png \\(Nordland pairs the seasons by file name\\)\nexit=2\n$")
add_test(NAME eval.panorama_spacing_out_of_range_is_named
  COMMAND sh -c "rm -rf ${eval_dir}-spacing && mkdir -p ${eval_dir}-spacing && printf '{\"panorama\": \"${PROJECT_SOURCE_DIR}/assets/polyhaven_studio/studio_small_01_tonemapped_1024x512.jpg\", \"spacing_deg\": 0.5}' > ${eval_dir}-spacing/panorama_set.json && $<TARGET_FILE:microsnap> eval ${eval_dir}-spacing; echo exit=$?")
set_tests_properties(eval.panorama_spacing_out_of_range_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "^error: microsnap eval: [^\n]*eval-spacing/panorama_set.json: spacing_deg expects a number in 1..180, got 0.5\nexit=2\n$")
# A TUM RGB-D sequence written here (no bundled recording has ground truth):
# 4 frames, the last two where the first two were (0.1 m off, the same
# images), so both queries are found; S1 the references' 10 m.
add_test(NAME eval.tum_sequence_with_ground_truth
  COMMAND sh -c "d=${eval_dir}-tum && rm -rf $d && mkdir -p $d/rgb && cp ${nordland_set}/summer/images-00200.png $d/rgb/1.png && cp ${nordland_set}/summer/images-00700.png $d/rgb/2.png && cp $d/rgb/1.png $d/rgb/3.png && cp $d/rgb/2.png $d/rgb/4.png && printf '1.0 rgb/1.png\\n2.0 rgb/2.png\\n3.0 rgb/3.png\\n4.0 rgb/4.png\\n' > $d/rgb.txt && printf '1.0 0 0 0 0 0 0 1\\n2.0 10 0 0 0 0 0 1\\n3.0 0.1 0 0 0 0 0 1\\n4.0 10.1 0 0 0 0 0 1\\n' > $d/groundtruth.txt && $<TARGET_FILE:microsnap> eval $d --method whole-image --out $d.json >/dev/null; echo exit=$?; cat $d.json")
set_tests_properties(eval.tum_sequence_with_ground_truth PROPERTIES PASS_REGULAR_EXPRESSION
  "whole-image on [^\n]*eval-tum: 2 queries, 2 references: WTA 1, Recall@1 1, [^\n]*\nexit=0\n{[^\n]*\"layout\":\"tum\",[^\n]*\"extent\":10.0,\"extent_unit\":\"m\",")

# Every include keeps to its folder's README rule; and the check fails, naming
# file and line, on a tree whose features/ includes graph/.
add_test(NAME layers.every_include_keeps_its_rule
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers_check.sh ${PROJECT_SOURCE_DIR})
add_test(NAME layers.a_forbidden_include_is_named
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers_check.sh ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/layers_bad)
set_tests_properties(layers.a_forbidden_include_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "features/bad.cpp:2: includes graph/view_graph.h, which features/README.md does not allow"
  FAIL_REGULAR_EXPRESSION "every include keeps")

# The docs say what the bundled data holds.
add_test(NAME docs.say_what_the_data_holds
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/docs_check.sh ${PROJECT_SOURCE_DIR})

# The thesis's experiments as scripts: exit 0 when every expectation holds.
# The -vision scripts are the same without a gyroscope: vision gives the orientation;
# gyro-calibration a mis-scaled, biased gyro calibrated from vision; pivot-roll
# the pivot rolling 30 degrees by the time the loop comes round; translation the
# camera moving 1.5 m inside a 5 m room (parallax) between two circles;
# two-rooms the thesis's two rooms joined by a door (places as sub-graphs),
# walked back out of unnoticed in two-rooms-unnoticed.
foreach(script pivot handheld aliased aliased-guard-only pivot-vision handheld-vision
               gyro-calibration gyro-calibration-roll pivot-roll translation kidnap
               two-rooms two-rooms-unnoticed)
  add_test(NAME headless.${script}
    COMMAND microsnap headless ${PROJECT_SOURCE_DIR}/assets/scripts/${script}.msnap --quiet)
endforeach()
# Kidnapped into a view the map never saw: lost, every answer unknown, no
# frame mapped from then on, and the relocalization expected fails (exit 1).
add_test(NAME headless.kidnap_to_an_unmapped_view_stays_lost
  COMMAND sh -c "$<TARGET_FILE:microsnap> headless ${CMAKE_CURRENT_SOURCE_DIR}/scripts/kidnap-unmapped.msnap --quiet; test $? -eq 1 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(headless.kidnap_to_an_unmapped_view_stays_lost PROPERTIES
  PASS_REGULAR_EXPRESSION "\"frames_not_mapped\": 3[0-9], \"relocalization_answers\": [0-9]+, \"relocalizations\": 0.*\"kind\": \"relocalized\", \"passed\": false, \"detail\": \"lost at t=5.4")
# A second session on a saved map: the map of kidnap-short saved, then a run
# starting on it (--map) looking elsewhere than the gyro's start, relocalized
# by its first frames; the map grows where the view is new.
add_test(NAME headless.second_session_on_a_saved_map
  COMMAND sh -c "rm -f ${CMAKE_CURRENT_BINARY_DIR}/kidnap-short.map && $<TARGET_FILE:microsnap> headless ${PROJECT_SOURCE_DIR}/assets/scripts/kidnap-short.msnap --quiet --save ${CMAKE_CURRENT_BINARY_DIR}/kidnap-short.map >/dev/null && $<TARGET_FILE:microsnap> headless ${PROJECT_SOURCE_DIR}/assets/scripts/second-session.msnap --quiet --map ${CMAKE_CURRENT_BINARY_DIR}/kidnap-short.map")
set_tests_properties(headless.second_session_on_a_saved_map PROPERTIES
  PASS_REGULAR_EXPRESSION "\"passed\": true, .*\"relocalizations\": 1, .*relocalized at t=0.3")
add_test(NAME headless.map_that_is_not_a_map_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap> headless ${PROJECT_SOURCE_DIR}/assets/scripts/second-session.msnap --quiet --map ${PROJECT_SOURCE_DIR}/assets/scripts/second-session.msnap; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(headless.map_that_is_not_a_map_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "second-session.msnap: map: map .[^ ]*second-session.msnap.: file is not a database")
# replay --save, then replay --map: the second run starts on the first's map
# and is localized in it; --map of a file that is not a map is refused (exit 2).
add_test(NAME replay.save_then_continue_on_the_map
  COMMAND sh -c "rm -f ${CMAKE_CURRENT_BINARY_DIR}/euroc.map && $<TARGET_FILE:microsnap> replay ${PROJECT_SOURCE_DIR}/assets/euroc_v1_01_2s --fast --quiet --save ${CMAKE_CURRENT_BINARY_DIR}/euroc.map && $<TARGET_FILE:microsnap> replay ${PROJECT_SOURCE_DIR}/assets/euroc_v1_01_2s --fast --quiet --map ${CMAKE_CURRENT_BINARY_DIR}/euroc.map")
set_tests_properties(replay.save_then_continue_on_the_map PROPERTIES
  PASS_REGULAR_EXPRESSION "saved the map \\([0-9]+ nodes, [0-9]+ arcs, [1-9][0-9]* keyframes\\).*\"localization\": \"localized\", \"relocalization_answers\": 1, \"relocalizations\": 1,")
add_test(NAME replay.map_that_is_not_a_map_is_refused
  COMMAND sh -c "$<TARGET_FILE:microsnap> replay ${PROJECT_SOURCE_DIR}/assets/euroc_v1_01_2s --fast --quiet --map ${PROJECT_SOURCE_DIR}/README.md; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(replay.map_that_is_not_a_map_is_refused PROPERTIES
  PASS_REGULAR_EXPRESSION "error: --map: map '.*README.md': file is not a database")
# Kidnaps on the mapped pivot: 30 random headings, every one relocalized
# within 5 degrees, none confidently wrong (exit 1 if one is).
add_test(NAME bench.relocalize_kidnaps_on_the_pivot
  COMMAND microsnap bench relocalize --trials 30)
set_tests_properties(bench.relocalize_kidnaps_on_the_pivot PROPERTIES
  PASS_REGULAR_EXPRESSION "\"trials\": 30, .*\"correct\": 30, \"confidently_wrong\": 0, \"unknown\": 0,")
# Every route search of bench route against Dijkstra on a synthetic graph,
# landmarks and the pruned snapshot included: no route of another length.
add_test(NAME bench.route_searches_agree_with_dijkstra
  COMMAND microsnap bench route --nodes 3000 --queries 40 --landmarks 8 --prune 1)
set_tests_properties(bench.route_searches_agree_with_dijkstra PROPERTIES
  PASS_REGULAR_EXPRESSION "\"disagree_with_dijkstra\": 0, .*\"astar_landmarks_on_snapshot\": {")
# The guard alone on a scene it was never tuned on, aliased (a quarter copied
# 120 degrees away), with the gyro and with vision: exit 1 on any false closure
# (before closures beyond the drift needed joint support, one per run).
add_test(NAME bench.aliasing_unseen_panorama
  COMMAND microsnap bench aliasing --seeds 1 --panorama
          ${PROJECT_SOURCE_DIR}/assets/polyhaven_studio/studio_small_01_tonemapped_1024x512.jpg)
# Real frames replayed without their gyro: all 40 mapped with the orientation from vision.
add_test(NAME replay.real_frames_without_their_gyro
  COMMAND microsnap replay ${PROJECT_SOURCE_DIR}/assets/euroc_v1_01_2s --fast --quiet --no-gyro)
set_tests_properties(replay.real_frames_without_their_gyro PROPERTIES
  PASS_REGULAR_EXPRESSION "\"frames\": 40, .*\"gyro_readings\": 0, ")
# A headless run recorded with its truth and replayed: scored as headless scores it.
add_test(NAME replay.recorded_script_scored_like_headless
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/recorded_script_scores.sh $<TARGET_FILE:microsnap>
          ${PROJECT_SOURCE_DIR}/assets ${CMAKE_CURRENT_BINARY_DIR}/recorded_script)
set_tests_properties(replay.recorded_script_scored_like_headless PROPERTIES
  PASS_REGULAR_EXPRESSION "recorded script scored as headless")
# A featureless half second at 90 deg/s: the route carries on through the gap (gyro only).
add_test(NAME headless.featureless_gap
  COMMAND microsnap headless ${CMAKE_CURRENT_SOURCE_DIR}/scripts/featureless.msnap --quiet)
# The same without a gyro: vision's last rate carries the turn across the gap.
add_test(NAME headless.featureless_gap_vision
  COMMAND microsnap headless ${CMAKE_CURRENT_SOURCE_DIR}/scripts/featureless-vision.msnap --quiet)
# A gyro whose clock runs 40 ms late: the pipeline estimates the offset within 5 ms.
add_test(NAME headless.clock_offset
  COMMAND microsnap headless ${CMAKE_CURRENT_SOURCE_DIR}/scripts/clock-offset.msnap --quiet)
# No command: the window's options need a display (exit 2 naming the option
# without one); any other option is named.
add_test(NAME cli.window_options_need_a_display
  COMMAND sh -c "env -u DISPLAY -u WAYLAND_DISPLAY $<TARGET_FILE:microsnap> --screenshot ${CMAKE_CURRENT_BINARY_DIR}/no-display.png --after-frames 10; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(cli.window_options_need_a_display PROPERTIES
  PASS_REGULAR_EXPRESSION "--screenshot is an option of the window, and no display can be opened")
add_test(NAME cli.unknown_option_without_command_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap> --after-frames 10 --no-such-option 3; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(cli.unknown_option_without_command_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "microsnap: unknown option '--no-such-option'")

# Exit codes: 2 for a bad script (naming file and line), 1 for a failed expectation.
add_test(NAME headless.bad_script_exits_2
  COMMAND sh -c "$<TARGET_FILE:microsnap> headless ${CMAKE_CURRENT_SOURCE_DIR}/scripts/bad_keyword.msnap; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(headless.bad_script_exits_2 PROPERTIES
  PASS_REGULAR_EXPRESSION "bad_keyword.msnap:3: .*rotat")
add_test(NAME headless.failed_expectation_exits_1
  COMMAND sh -c "$<TARGET_FILE:microsnap> headless ${CMAKE_CURRENT_SOURCE_DIR}/scripts/failing_expectation.msnap --quiet; test $? -eq 1 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(headless.failed_expectation_exits_1 PROPERTIES
  PASS_REGULAR_EXPRESSION "failing_expectation.msnap:6: expectation failed: route yaw")

# Live mode end to end: microsnap-send -> UDP loopback -> microsnap live (recording)
# -> microsnap replay; live, replay and headless must build the same graph.
add_test(NAME live.send_live_record_replay_match_headless
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/live_roundtrip.sh $<TARGET_FILE:microsnap>
          $<TARGET_FILE:microsnap-send> ${CMAKE_CURRENT_SOURCE_DIR}/scripts/live-pivot.msnap 57611
          ${CMAKE_CURRENT_BINARY_DIR}/live_roundtrip)
set_tests_properties(live.send_live_record_replay_match_headless PROPERTIES TIMEOUT 300)
# An image folder and a video file of a pivot, without a gyro: the route at the end
# turns as the camera did (vision alone gives the orientation).
# The web sender page in headless chromium against microsnap-send's stream of
# the same motion.  It keeps a browser and microsnap busy in real time for
# about 40 s: it takes both cores.  Not in the sanitized tree (nor its clip
# maker): the browser's real-time run there would cost minutes and find
# nothing the live and web server tests do not.
if(NOT MICROSNAP_SANITIZE)
  add_executable(make_y4m make_y4m.cpp)
  target_link_libraries(make_y4m PRIVATE opencv_core opencv_imgcodecs microsnap_warnings)
  add_test(NAME web.browser_sender
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/web_sender.sh $<TARGET_FILE:microsnap>
            $<TARGET_FILE:microsnap-send> $<TARGET_FILE:make_y4m>
            ${CMAKE_CURRENT_BINARY_DIR}/web_sender)
  set_tests_properties(web.browser_sender PROPERTIES PROCESSORS 2 TIMEOUT 300
    PASS_REGULAR_EXPRESSION "the web sender streams like microsnap-send")
endif()
add_executable(make_video make_video.cpp)
target_link_libraries(make_video PRIVATE opencv_core opencv_imgcodecs opencv_videoio
                      microsnap_warnings)
add_test(NAME live.video_and_images_route_without_gyro
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/live_no_gyro.sh $<TARGET_FILE:microsnap>
          $<TARGET_FILE:microsnap-send> $<TARGET_FILE:make_video>
          ${CMAKE_CURRENT_SOURCE_DIR}/scripts/pivot-frames.msnap 57623
          ${CMAKE_CURRENT_BINARY_DIR}/live_no_gyro)
set_tests_properties(live.video_and_images_route_without_gyro PROPERTIES
  PASS_REGULAR_EXPRESSION "an image folder and a video file route without a gyro")
add_test(NAME live.image_folder_without_gyro
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/live_images.sh $<TARGET_FILE:microsnap>
          $<TARGET_FILE:microsnap-send> ${PROJECT_SOURCE_DIR}/assets/euroc_v1_01_excerpt/mav0/cam0/data
          57613 ${CMAKE_CURRENT_BINARY_DIR}/live_images)
add_test(NAME live.bad_key_file_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap> live --key-file ${CMAKE_CURRENT_BINARY_DIR}/no-such.key; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(live.bad_key_file_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "cannot read key file '.*no-such.key'")
# headless --save: the run's graph kept in a map file, or the file named when it cannot be.
add_test(NAME headless.save_writes_a_map
  COMMAND sh -c "rm -f ${CMAKE_CURRENT_BINARY_DIR}/pivot-frames.map && $<TARGET_FILE:microsnap> headless ${CMAKE_CURRENT_SOURCE_DIR}/scripts/pivot-frames.msnap --quiet --save ${CMAKE_CURRENT_BINARY_DIR}/pivot-frames.map >/dev/null && test -s ${CMAKE_CURRENT_BINARY_DIR}/pivot-frames.map")
set_tests_properties(headless.save_writes_a_map PROPERTIES
  PASS_REGULAR_EXPRESSION "saved the map \\([0-9]+ nodes, [0-9]+ arcs, [0-9]+ keyframes\\) to .*pivot-frames.map")
add_test(NAME headless.save_to_a_folder_that_is_none_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap> headless ${CMAKE_CURRENT_SOURCE_DIR}/scripts/pivot-frames.msnap --quiet --save /proc/no/such.map >/dev/null; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(headless.save_to_a_folder_that_is_none_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "error: --save: map '/proc/no/such.map': cannot write")
# microsnap map info / export on a map headless made (the fixture): each
# command's output, and each refusal (exit 2) naming what is wrong.
set(map_cli ${CMAKE_CURRENT_BINARY_DIR}/map_cli)
add_test(NAME map.a_map_to_read
  COMMAND sh -c "rm -rf ${map_cli} && mkdir -p ${map_cli} && $<TARGET_FILE:microsnap> headless ${CMAKE_CURRENT_SOURCE_DIR}/scripts/pivot-frames.msnap --quiet --save ${map_cli}/pivot.map >/dev/null")
set_tests_properties(map.a_map_to_read PROPERTIES FIXTURES_SETUP map_cli)
add_test(NAME map.info_tells_the_meta
  COMMAND microsnap map info ${map_cli}/pivot.map)
set_tests_properties(map.info_tells_the_meta PROPERTIES FIXTURES_REQUIRED map_cli
  PASS_REGULAR_EXPRESSION "schema:    3\nsource:    microsnap headless [^\n]*pivot-frames.msnap\ncreated:   20[0-9-]+T[0-9:]+Z\nnodes:     [1-9][0-9]+\narcs:      [1-9][0-9]+\nkeyframes: [0-9]+\nwords:     [0-9]+ ")
find_program(XMLLINT xmllint)  # Debian: libxml2-utils; without it the GraphML is checked by the unit test alone
set(xml_check "true")
if(XMLLINT)
  set(xml_check "${XMLLINT} --noout ${map_cli}/pivot.graphml")
endif()
add_test(NAME map.export_graphml
  COMMAND sh -c "rm -f ${map_cli}/pivot.graphml && $<TARGET_FILE:microsnap> map export ${map_cli}/pivot.map --format graphml --out ${map_cli}/pivot.graphml && ${xml_check} && grep -c '<node id=' ${map_cli}/pivot.graphml")
set_tests_properties(map.export_graphml PROPERTIES FIXTURES_REQUIRED map_cli
  PASS_REGULAR_EXPRESSION "exported the map \\(([0-9]+) nodes, [0-9]+ arcs\\) as graphml to [^\n]*pivot.graphml\n[1-9][0-9]+\n")
add_test(NAME map.export_csv_writes_a_folder
  COMMAND sh -c "rm -rf ${map_cli}/csv && $<TARGET_FILE:microsnap> map export ${map_cli}/pivot.map --format csv --out ${map_cli}/csv && head -1 ${map_cli}/csv/nodes.csv ${map_cli}/csv/arcs.csv")
set_tests_properties(map.export_csv_writes_a_folder PROPERTIES FIXTURES_REQUIRED map_cli
  PASS_REGULAR_EXPRESSION "as csv to [^\n]*csv\n.*nodes.csv <==\nid,azimuth_deg,elevation_deg,laplacian,observations,first_frame,last_frame,merged_into\n.*arcs.csv <==\nsource,target,dyaw_deg,dpitch_deg,count,length_deg")
add_test(NAME map.export_lgf
  COMMAND sh -c "rm -f ${map_cli}/pivot.lgf && $<TARGET_FILE:microsnap> map export ${map_cli}/pivot.map --format lgf --out ${map_cli}/pivot.lgf && head -2 ${map_cli}/pivot.lgf")
set_tests_properties(map.export_lgf PROPERTIES FIXTURES_REQUIRED map_cli
  PASS_REGULAR_EXPRESSION "as lgf to [^\n]*pivot.lgf\n@nodes\nlabel\tazimuth_deg\televation_deg")
add_test(NAME map.export_keeps_an_existing_file
  COMMAND sh -c "echo mine > ${map_cli}/kept.lgf && $<TARGET_FILE:microsnap> map export ${map_cli}/pivot.map --format lgf --out ${map_cli}/kept.lgf; test $? -eq 2 && grep -x mine ${map_cli}/kept.lgf || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(map.export_keeps_an_existing_file PROPERTIES FIXTURES_REQUIRED map_cli
  PASS_REGULAR_EXPRESSION "error: microsnap map export: --out: '[^']*kept.lgf' exists \\(--force replaces it\\)")
add_test(NAME map.export_to_a_folder_that_is_none_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap> map export ${map_cli}/pivot.map --format lgf --out /proc/no/such.lgf; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(map.export_to_a_folder_that_is_none_is_named PROPERTIES FIXTURES_REQUIRED map_cli
  PASS_REGULAR_EXPRESSION "error: microsnap map export: --out: cannot write '/proc/no/such.lgf': No such file or directory")
add_test(NAME map.export_needs_a_format
  COMMAND sh -c "$<TARGET_FILE:microsnap> map export ${map_cli}/pivot.map --out x.xml; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(map.export_needs_a_format PROPERTIES
  PASS_REGULAR_EXPRESSION "error: microsnap map export: --format is needed: graphml, csv or lgf")
add_test(NAME map.export_names_an_unknown_format
  COMMAND sh -c "$<TARGET_FILE:microsnap> map export ${map_cli}/pivot.map --format xml --out x.xml; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(map.export_names_an_unknown_format PROPERTIES
  PASS_REGULAR_EXPRESSION "--format expects graphml, csv or lgf, got 'xml'")
add_test(NAME map.info_of_a_missing_file_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap> map info ${map_cli}/none.map; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(map.info_of_a_missing_file_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "error: microsnap map info: map '[^']*none.map': missing")
add_test(NAME map.export_of_a_file_that_is_no_map_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap> map export ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt --format csv --out ${map_cli}/never; test $? -eq 2 && test ! -e ${map_cli}/never || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(map.export_of_a_file_that_is_no_map_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "error: microsnap map export: map '[^']*CMakeLists.txt': file is not a database")
# bench map on a small graph: the loaded digest is the saved one (no timing is checked).
add_test(NAME map.bench_loads_the_digest_it_saved
  COMMAND microsnap bench map --nodes 3000 --arcs-per-node 16 --keyframes 20 --features 50 --repeat 1 --dir ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(map.bench_loads_the_digest_it_saved PROPERTIES
  PASS_REGULAR_EXPRESSION "map bench: 3000 nodes, [0-9]+ arcs .*20 keyframes of 50 features, 256 words.*digest +[0-9a-f]+ \\(every load gave the same\\)")
# The web page's options: each refusal names what is wrong, before anything listens.
add_test(NAME live.web_options_need_web
  COMMAND sh -c "$<TARGET_FILE:microsnap> live --port 0 --web-token abcdefgh; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(live.web_options_need_web PROPERTIES
  PASS_REGULAR_EXPRESSION "--web-token and --web-http need --web")
add_test(NAME live.web_refuses_a_key_file
  COMMAND sh -c "$<TARGET_FILE:microsnap> live --port 0 --web --key-file /etc/hostname; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(live.web_refuses_a_key_file PROPERTIES
  PASS_REGULAR_EXPRESSION "--web with --key-file: a page cannot sign")
add_test(NAME live.web_token_is_bounded
  COMMAND sh -c "$<TARGET_FILE:microsnap> live --port 0 --web 0 --web-token 'NO/TOKEN'; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(live.web_token_is_bounded PROPERTIES
  PASS_REGULAR_EXPRESSION "--web-token expects 8..64 lowercase letters and digits, got 'NO/TOKEN'")
add_test(NAME live.web_plain_http_only_on_loopback
  COMMAND sh -c "$<TARGET_FILE:microsnap> live --port 0 --web 0 --web-http --web-bind 0.0.0.0; test $? -eq 1 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(live.web_plain_http_only_on_loopback PROPERTIES
  PASS_REGULAR_EXPRESSION "--web-http serves the page without TLS.*not 0.0.0.0")
# A key file that is no small regular file is named at once, never read or waited on.
add_test(NAME live.key_file_that_is_a_device_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap> live --port 0 --key-file /dev/zero; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(live.key_file_that_is_a_device_is_named PROPERTIES TIMEOUT 20
  PASS_REGULAR_EXPRESSION "key file '/dev/zero' is not a regular file")
add_test(NAME send.key_file_that_is_a_directory_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap-send> --images . --key-file ${CMAKE_CURRENT_SOURCE_DIR}; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(send.key_file_that_is_a_directory_is_named PROPERTIES TIMEOUT 20
  PASS_REGULAR_EXPRESSION "key file '.*tests' is a directory")
add_test(NAME live.refuses_to_overwrite_a_recording
  COMMAND sh -c "$<TARGET_FILE:microsnap> live --port 0 --record ${PROJECT_SOURCE_DIR}/assets/euroc_v1_01_excerpt/mav0; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(live.refuses_to_overwrite_a_recording PROPERTIES
  PASS_REGULAR_EXPRESSION "already holds a recording")
# --record that cannot be written fails before streaming (exit 2, the path named).
add_test(NAME live.record_on_a_file_fails_before_streaming
  COMMAND sh -c "$<TARGET_FILE:microsnap> live --port 0 --record ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(live.record_on_a_file_fails_before_streaming PROPERTIES TIMEOUT 20
  PASS_REGULAR_EXPRESSION "--record: '.*CMakeLists.txt' is not a folder")
add_test(NAME live.record_where_nothing_can_be_written_fails_before_streaming
  COMMAND sh -c "$<TARGET_FILE:microsnap> live --port 0 --record /proc/microsnap-recording; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(live.record_where_nothing_can_be_written_fails_before_streaming PROPERTIES
  TIMEOUT 20 PASS_REGULAR_EXPRESSION "--record: '/proc/microsnap-recording'")
# A run that maps no frame exits 1 and says why: here every datagram lacks the key.
add_test(NAME live.no_frame_mapped_exits_1_with_the_reason
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/live_locked_out.sh $<TARGET_FILE:microsnap>
          $<TARGET_FILE:microsnap-send> ${PROJECT_SOURCE_DIR}/assets/euroc_v1_01_excerpt/mav0/cam0/data
          57617 ${CMAKE_CURRENT_BINARY_DIR}/live_locked_out)
set_tests_properties(live.no_frame_mapped_exits_1_with_the_reason PROPERTIES TIMEOUT 90)
# Keyed sessions are bound to the receiver: a sender that cannot read answers
# is refused by name, or taken with --allow-unbound.
add_test(NAME live.keyed_sender_that_cannot_be_bound
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/live_unbound.sh $<TARGET_FILE:microsnap>
          $<TARGET_FILE:microsnap-send> ${PROJECT_SOURCE_DIR}/assets/euroc_v1_01_excerpt/mav0/cam0/data
          57619 ${CMAKE_CURRENT_BINARY_DIR}/live_unbound)
set_tests_properties(live.keyed_sender_that_cannot_be_bound PROPERTIES TIMEOUT 90)
# The real programs through `microsnap relay` at 5% loss each way: every frame
# accounted for, none corrupted, and the answers (binding, reports, parity) at work.
add_test(NAME live.through_a_lossy_relay
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/live_lossy_relay.sh $<TARGET_FILE:microsnap>
          $<TARGET_FILE:microsnap-send> ${PROJECT_SOURCE_DIR}/assets/scripts/pivot.msnap
          57621 57622 ${CMAKE_CURRENT_BINARY_DIR}/live_lossy_relay)
set_tests_properties(live.through_a_lossy_relay PROPERTIES TIMEOUT 120)
add_test(NAME send.needs_one_source
  COMMAND sh -c "$<TARGET_FILE:microsnap-send> --to 127.0.0.1:5600; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(send.needs_one_source PROPERTIES
  PASS_REGULAR_EXPRESSION "exactly one source")
add_test(NAME send.ipv6_without_brackets_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap-send> --images . --to ::1:5600; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(send.ipv6_without_brackets_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "an IPv6 address goes in brackets, as \\[::1\\]:5600")
add_test(NAME send.bad_port_is_named
  COMMAND sh -c "$<TARGET_FILE:microsnap-send> --images . --to 127.0.0.1:99999; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(send.bad_port_is_named PROPERTIES
  PASS_REGULAR_EXPRESSION "--to: '99999' is not a port number")

# Replay: the bundled excerpt of the public EuRoC V1_01 sequence (PNG, 752x480,
# pinhole-radtan), and recordings broken on purpose.
add_test(NAME replay.euroc_excerpt
  COMMAND microsnap replay ${PROJECT_SOURCE_DIR}/assets/euroc_v1_01_excerpt --fast --quiet --no-progress)
set_tests_properties(replay.euroc_excerpt PROPERTIES
  PASS_REGULAR_EXPRESSION "\"mode\": \"replay\".*\"frames\": 6, .*\"distortion\": \"radial-tangential\".*\"gyro_readings\": [1-9]")
add_test(NAME replay.broken_recording_names_file_and_line
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/broken_recording.sh $<TARGET_FILE:microsnap>
          ${PROJECT_SOURCE_DIR}/assets/euroc_v1_01_excerpt ${CMAKE_CURRENT_BINARY_DIR}/broken_recording)
add_test(NAME replay.missing_recording_exits_2
  COMMAND sh -c "$<TARGET_FILE:microsnap> replay ${CMAKE_CURRENT_BINARY_DIR}/no-such-recording; test $? -eq 2 || echo \"microsnap-test: a check failed (status $?)\"")
set_tests_properties(replay.missing_recording_exits_2 PROPERTIES
  PASS_REGULAR_EXPRESSION "no-such-recording")

# The window under Xvfb (not under the sanitizers: Mesa's and GLFW's own
# allocations would read as leaks).  Each under its own Xvfb (xvfb.sh: the
# server picks a free display itself), one at a time (RESOURCE_LOCK: each
# window rasterises on the CPU, two at once starve the processing they watch).
if(NOT MICROSNAP_SANITIZE)
  add_executable(png_check png_check.cpp)  # the screenshots' check, for these tests only
  target_link_libraries(png_check PRIVATE opencv_core opencv_imgcodecs opencv_imgproc
                        microsnap_warnings)
  add_test(NAME ui.click_routes_and_screenshot
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/ui_screenshot.sh $<TARGET_FILE:microsnap>
            $<TARGET_FILE:png_check> ${PROJECT_SOURCE_DIR}/assets/scripts/pivot.msnap
            ${CMAKE_CURRENT_BINARY_DIR}/ui_screenshot)
  set_tests_properties(ui.click_routes_and_screenshot PROPERTIES TIMEOUT 300 RESOURCE_LOCK display)
  # No command: the window on the bundled pivot takes the window's options.
  add_test(NAME ui.no_command_takes_window_options
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/ui_no_command.sh $<TARGET_FILE:microsnap>
            $<TARGET_FILE:png_check> ${CMAKE_CURRENT_BINARY_DIR}/ui_no_command)
  set_tests_properties(ui.no_command_takes_window_options PROPERTIES TIMEOUT 300 RESOURCE_LOCK display)
  # A route back over the +-180 seam: drawn at both edges of the canvas.
  add_test(NAME ui.route_across_the_seam
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/ui_screenshot.sh $<TARGET_FILE:microsnap>
            $<TARGET_FILE:png_check> ${PROJECT_SOURCE_DIR}/assets/scripts/pivot.msnap
            ${CMAKE_CURRENT_BINARY_DIR}/ui_seam 200 150,-5 seam)
  set_tests_properties(ui.route_across_the_seam PROPERTIES TIMEOUT 300 RESOURCE_LOCK display)
  # The same over a live stream: microsnap-send -> UDP loopback -> microsnap live --ui.
  add_test(NAME ui.live_click_routes_and_screenshot
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/ui_live.sh $<TARGET_FILE:microsnap>
            $<TARGET_FILE:microsnap-send> $<TARGET_FILE:png_check>
            ${CMAKE_CURRENT_SOURCE_DIR}/scripts/live-pivot.msnap 57615
            ${CMAKE_CURRENT_BINARY_DIR}/ui_live)
  set_tests_properties(ui.live_click_routes_and_screenshot PROPERTIES TIMEOUT 300 RESOURCE_LOCK display)
  # The Benchmark panel (--benchmark): the lines it showed are microsnap eval's
  # figures for whole-image on the corridor subset (docs/EVAL.md), with its
  # three plots; a folder that is none shows the loader's error, no crash.
  set(bench_dir ${CMAKE_CURRENT_BINARY_DIR}/ui_benchmark)
  add_test(NAME ui.benchmark_panel_shows_the_evaluation
    COMMAND sh -c "rm -rf ${bench_dir} && mkdir -p ${bench_dir} && sh ${CMAKE_CURRENT_SOURCE_DIR}/xvfb.sh $<TARGET_FILE:microsnap> headless ${PROJECT_SOURCE_DIR}/assets/scripts/pivot.msnap --ui --screenshot ${bench_dir}/window.png --after-frames 30 --state ${bench_dir}/state.json --benchmark ${eval_set} --benchmark-method whole-image 2>/dev/null; echo exit=$?; $<TARGET_FILE:png_check> ${bench_dir}/window.png 1600 900 >/dev/null && echo decoded; cat ${bench_dir}/state.json")
  set_tests_properties(ui.benchmark_panel_shows_the_evaluation PROPERTIES TIMEOUT 300 RESOURCE_LOCK display
    PASS_REGULAR_EXPRESSION "exit=0\ndecoded\n.*\"benchmark\": {\"state\": \"done\", \"lines\": \\[\"whole-image on vprbench_corridor_7: 7 queries, 7 references\", \"WTA 0.857   Recall@1 0.857   Recall@5 1.000\", \"AUC 0.676   A 0.729   MCL [0-9.]+\", \"[0-9.]+ ms per query \\(median\\)\"\\], \"error\": \"\", \"plots_shown\": 3}")
  add_test(NAME ui.benchmark_panel_names_a_bad_folder
    COMMAND sh -c "rm -rf ${bench_dir}-bad && mkdir -p ${bench_dir}-bad && sh ${CMAKE_CURRENT_SOURCE_DIR}/xvfb.sh $<TARGET_FILE:microsnap> headless ${PROJECT_SOURCE_DIR}/assets/scripts/pivot.msnap --ui --screenshot ${bench_dir}-bad/window.png --after-frames 10 --state ${bench_dir}-bad/state.json --benchmark ${bench_dir}-bad/none 2>/dev/null; echo exit=$?; cat ${bench_dir}-bad/state.json")
  set_tests_properties(ui.benchmark_panel_names_a_bad_folder PROPERTIES TIMEOUT 300 RESOURCE_LOCK display
    PASS_REGULAR_EXPRESSION "exit=0\n.*\"benchmark\": {\"state\": \"failed\", \"lines\": \\[\\], \"error\": \"[^\"]*ui_benchmark-bad/none: no such folder\", \"plots_shown\": 0}")
endif()

if(MICROSNAP_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

if(MICROSNAP_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# Scheduling with ctest -j: a clean clone has no timings of an earlier run
# (Testing/Temporary/CTestCostData.txt), so the tests would start in the order
# they are defined and a long one started late ends the run alone on one core.
# COST (about the seconds each took in a clean-clone run, Release or sanitized,
# whichever is longer) starts the longest first; later runs use their own timings.
set(microsnap_test_costs
  live.video_and_images_route_without_gyro:45 headless.translation:20
  live.through_a_lossy_relay:19 headless.save_to_a_folder_that_is_none_is_named:17
  map.a_map_to_read:17 headless.save_writes_a_map:16 replay.save_then_continue_on_the_map:13
  replay.recorded_script_scored_like_headless:12 headless.featureless_gap_vision:12
  headless.gyro-calibration-roll:11 headless.gyro-calibration:11
  live.no_frame_mapped_exits_1_with_the_reason:9 headless.failed_expectation_exits_1:9
  live.send_live_record_replay_match_headless:8 bench.aliasing_unseen_panorama:8
  bench.relocalize_kidnaps_on_the_pivot:6 replay.real_frames_without_their_gyro:6
  headless.pivot:6 headless.pivot-roll:6 headless.pivot-vision:6)
if(NOT MICROSNAP_SANITIZE)
  # The window tests run one at a time (RESOURCE_LOCK display): about 30 s in a row.
  list(APPEND microsnap_test_costs ui.route_across_the_seam:30 ui.live_click_routes_and_screenshot:30
       ui.click_routes_and_screenshot:30 ui.no_command_takes_window_options:30)
endif()
foreach(entry IN LISTS microsnap_test_costs)
  string(REPLACE ":" ";" entry ${entry})
  list(GET entry 0 name)
  list(GET entry 1 cost)
  set_tests_properties(${name} PROPERTIES COST ${cost})
endforeach()

# CTest judges a test that has a PASS_REGULAR_EXPRESSION by its output
# alone, not by its exit status: the commands above that check a status
# (`...; test $? -eq 2`, and what follows it) say so when the check fails,
# and that line fails the test.
get_directory_property(microsnap_tests TESTS)
foreach(t IN LISTS microsnap_tests)
  set_property(TEST ${t} APPEND PROPERTY FAIL_REGULAR_EXPRESSION "microsnap-test: a check failed")
endforeach()
