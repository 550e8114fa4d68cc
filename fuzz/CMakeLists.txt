# Fuzz targets: each <name>_fuzz.cc defines LLVMFuzzerTestOneInput for one reader
# of user files. With RETARGET_FUZZ (clang) they link with libFuzzer and scripts/fuzz runs
# them; otherwise each links replay_main.cc and CTest replays its checked-in corpus
# (corpus/<name>/), under the sanitizers in the sanitized build.
set(RETARGET_FUZZ_TARGETS pts rig_yaml config track_jsonl openface_csv expression_track video plan batch_list segment_identity)
set(fuzz_libs_pts retarget_rig)
set(fuzz_libs_rig_yaml retarget_rig opencv_imgcodecs)
set(fuzz_libs_config retarget_app)
set(fuzz_libs_track_jsonl retarget_track)
set(fuzz_libs_openface_csv retarget_track)
set(fuzz_libs_expression_track retarget_fit)
set(fuzz_libs_video retarget_media)
set(fuzz_libs_plan retarget_app)
set(fuzz_libs_batch_list retarget_app)
set(fuzz_libs_segment_identity retarget_app)

foreach(name ${RETARGET_FUZZ_TARGETS})
  if(RETARGET_FUZZ)
    add_executable(fuzz_${name} ${name}_fuzz.cc)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${name} ${name}_fuzz.cc replay_main.cc)
    add_test(NAME "fuzz corpus replay: ${name}"
      COMMAND fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties("fuzz corpus replay: ${name}" PROPERTIES LABELS unit)
  endif()
  retarget_target(fuzz_${name})
  target_compile_definitions(fuzz_${name} PRIVATE RETARGET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(fuzz_${name} PRIVATE ${fuzz_libs_${name}})
endforeach()
