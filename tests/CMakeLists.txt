find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(retarget_testing testing/helpers.cc testing/synthetic_rig.cc testing/mirror_rig.cc
  testing/moving_face.cc testing/paths.cc testing/face_generator.cc testing/ground_truth.cc
  testing/test_photos.cc testing/expression_photo.cc testing/bench_cases.cc
  testing/image_measures.cc testing/turning_head.cc testing/live_harness.cc)
retarget_target(retarget_testing)
target_link_libraries(retarget_testing PUBLIC Catch2::Catch2 retarget_rig retarget_track
  retarget_media retarget_decode retarget_synthesize opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d)
target_compile_definitions(retarget_testing PRIVATE
  RETARGET_BINARY="$<TARGET_FILE:retarget>" RETARGET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(retarget_testing retarget)

# Catch2's header and OpenCV's core, parsed once for every test source (3.5 s a source
# otherwise, half the build of the tests).
add_library(retarget_test_pch OBJECT testing/pch.cc)
retarget_target(retarget_test_pch)
target_link_libraries(retarget_test_pch PRIVATE Catch2::Catch2 opencv_core)
target_compile_definitions(retarget_test_pch PRIVATE RETARGET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_precompile_headers(retarget_test_pch PRIVATE <catch2/catch.hpp> <opencv2/core.hpp>)

# retarget_test(NAME LABEL source...): one Catch2 executable, its cases registered with CTest
# under LABEL (unit: algorithms and pipeline, no video; video: the binary on clips). A case
# that prints "SKIPPED: <reason>" (testing/test_photos.h: the research data is absent) is
# reported as skipped.
function(retarget_test name label)
  add_executable(${name} ${ARGN})
  retarget_target(${name})
  target_link_libraries(${name} PRIVATE retarget_testing retarget_app Catch2::Catch2WithMain)
  target_compile_definitions(${name} PRIVATE RETARGET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_precompile_headers(${name} REUSE_FROM retarget_test_pch)
  # Cases tagged [heavy] (long generated clips, beside plain dlib or through the whole job as
  # in the regression suite) take paths the shorter cases take too: they add nothing a
  # sanitizer would find that those miss, and take minutes under it, so are left out there.
  if(RETARGET_SANITIZE)
    set(spec TEST_SPEC "~[heavy]")
  else()
    set(spec)
  endif()
  # The cases through the whole binary take seconds each, the unit cases milliseconds: CTest
  # starts the costlier first (on a fresh tree it has no timings of its own), so the last
  # minute is not one long case on one core while the other idles.
  set(cost 1)
  if(label STREQUAL "cli" OR label STREQUAL "regression")
    set(cost 10)
  elseif(label STREQUAL "video")
    set(cost 5)
  endif()
  catch_discover_tests(${name} ${spec} PROPERTIES LABELS ${label} COST ${cost}
    SKIP_REGULAR_EXPRESSION "SKIPPED: ")
endfunction()

retarget_test(base_test unit base/safe_output_test.cc base/text_test.cc)
retarget_test(pipeline_test unit pipeline/options_test.cc pipeline/runner_test.cc)
retarget_test(app_test unit app/config_test.cc app/pose_plot_test.cc app/report_test.cc
  app/layers_test.cc app/plan_test.cc)
target_link_libraries(app_test PRIVATE yaml-cpp)
retarget_test(media_test unit media/image_io_test.cc)
retarget_test(face_test unit face/iris_test.cc)
retarget_test(video_io_test video media/video_io_test.cc media/video_reader_test.cc
  media/image_file_test.cc stages/encode/encode_stage_test.cc)
retarget_test(rig_test unit stages/rig/geometry_test.cc stages/rig/pts_io_test.cc
  stages/rig/triangulation_test.cc stages/rig/rig_test.cc stages/rig/rig_model_test.cc)
target_link_libraries(rig_test PRIVATE retarget_rig)
retarget_test(synthesize_test unit stages/synthesize/texture_mapper_test.cc
  stages/synthesize/reference_render_test.cc stages/synthesize/synthesize_stage_test.cc
  stages/synthesize/two_views_test.cc stages/synthesize/lid_painter_test.cc
  stages/synthesize/mouth_inside_test.cc stages/synthesize/added_photo_test.cc)
target_link_libraries(synthesize_test PRIVATE retarget_synthesize retarget_orient)
retarget_test(orient_test unit stages/orient/orient_stage_test.cc)
target_link_libraries(orient_test PRIVATE retarget_orient retarget_synthesize)

retarget_test(track_test unit stages/track/landmark_detector_test.cc stages/track/track_io_test.cc
  stages/track/cnn_face_detector_test.cc
  stages/track/face_tracker_test.cc stages/track/point_fusion_test.cc stages/track/shape_model_test.cc
  stages/track/track_backfill_test.cc stages/track/track_stage_test.cc)
target_link_libraries(track_test PRIVATE retarget_track retarget_decode dlib::dlib)
# It instantiates dlib's detector too, and the linker may keep its copy for the library's.
retarget_unsanitized(stages/track/shape_model_test.cc)
retarget_test(cli_test cli app/render_test.cc app/retarget_test.cc)
retarget_test(composite_test unit stages/composite/compositor_test.cc
  stages/composite/composite_stage_test.cc)
target_link_libraries(composite_test PRIVATE retarget_composite)
retarget_test(fit_test unit stages/fit/frame_fitter_test.cc stages/fit/fit_stage_test.cc
  stages/fit/gaze_follower_test.cc stages/fit/online_rest_test.cc)
target_link_libraries(fit_test PRIVATE retarget_fit)
retarget_test(generator_test cli app/generator_test.cc)
retarget_test(live_test cli app/live_test.cc)
retarget_test(install_test cli app/install_test.cc)
retarget_test(few_points_test cli app/few_points_test.cc)
retarget_test(steady_face_test cli app/steady_face_test.cc)
target_link_libraries(generator_test PRIVATE retarget_track nlohmann_json::nlohmann_json)
retarget_test(regression_test regression regression/regression_test.cc)
target_link_libraries(regression_test PRIVATE yaml-cpp)
retarget_test(bad_input_test cli app/bad_input_test.cc)
retarget_test(segments_test cli app/segments_test.cc)
target_link_libraries(segments_test PRIVATE yaml-cpp)

# Benchmarks and the fixture tools (not tests): scripts/bench*, scripts/make-example build
# them (the `tools` target) and run them from build/; the tests' build leaves them out, and
# the sanitized build does not define them.
if(NOT RETARGET_SANITIZE)
  # The tools' Catch session, compiled once for all (the helpers they call check with Catch).
  add_library(retarget_catch_runner OBJECT testing/catch_runner.cc)
  target_link_libraries(retarget_catch_runner PRIVATE Catch2::Catch2)
  add_executable(synthesize_bench bench/synthesize_bench.cc)
  target_link_libraries(synthesize_bench PRIVATE retarget_synthesize retarget_composite
    retarget_testing retarget_catch_runner)
  add_executable(track_bench bench/track_bench.cc)
  target_link_libraries(track_bench PRIVATE retarget_track retarget_testing retarget_catch_runner)
  add_executable(upper_face_bench bench/upper_face_bench.cc)
  target_link_libraries(upper_face_bench PRIVATE retarget_track retarget_testing
    retarget_catch_runner opencv_imgcodecs)
  add_executable(detect_bench bench/detect_bench.cc)
  target_link_libraries(detect_bench PRIVATE retarget_track retarget_testing retarget_catch_runner
    opencv_objdetect)
  add_executable(expression_bench bench/expression_bench.cc)
  target_link_libraries(expression_bench PRIVATE retarget_testing retarget_fit retarget_catch_runner)
  add_executable(composite_bench bench/composite_bench.cc)
  target_link_libraries(composite_bench PRIVATE retarget_testing retarget_catch_runner)
  add_executable(live_bench bench/live_bench.cc)
  target_link_libraries(live_bench PRIVATE retarget_testing retarget_catch_runner)
  add_executable(few_points_bench bench/few_points_bench.cc)
  target_link_libraries(few_points_bench PRIVATE retarget_testing retarget_catch_runner)
  add_executable(bench_fixtures bench/bench_fixtures.cc)
  target_link_libraries(bench_fixtures PRIVATE retarget_testing retarget_catch_runner)
  add_executable(make_example testing/make_example.cc)
  target_link_libraries(make_example PRIVATE retarget_testing retarget_catch_runner)
  set(tools synthesize_bench track_bench upper_face_bench detect_bench expression_bench composite_bench live_bench few_points_bench bench_fixtures
    make_example)
  foreach(tool ${tools} retarget_catch_runner)
    retarget_target(${tool})
    set_target_properties(${tool} PROPERTIES EXCLUDE_FROM_ALL ON)
  endforeach()
  add_custom_target(tools DEPENDS ${tools})
endif()

# In the sanitized build: one whole main job on the bundled example under LeakSanitizer
# (the cli tests run the sanitized binary too; this one names the check). LSan fails the
# run with exit 23 on any leak.
if(RETARGET_SANITIZE)
  add_test(NAME "leak check: a whole retarget run on the example"
    COMMAND retarget -q --input ${PROJECT_SOURCE_DIR}/examples/reference.mp4
      --rig ${PROJECT_SOURCE_DIR}/examples/subject -o ${PROJECT_BINARY_DIR}/leak-check.mp4
      --report ${PROJECT_BINARY_DIR}/leak-check.jsonl --overwrite)
  set_tests_properties("leak check: a whole retarget run on the example" PROPERTIES
    LABELS cli ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:exitcode=23")
endif()
