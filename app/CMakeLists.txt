# The application: the configuration of all stages, the job, the command line, main().
add_library(retarget_app config.cc job.cc cli.cc libav_log.cc rig_commands.cc report.cc
  video_commands.cc segments.cc batch.cc pose_plot.cc debug_video.cc side_outputs.cc)
retarget_target(retarget_app)
target_include_directories(retarget_app PUBLIC ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(retarget_app PUBLIC retarget_pipeline retarget_media retarget_decode retarget_encode
  retarget_rig retarget_synthesize retarget_composite retarget_track retarget_fit retarget_orient
  PRIVATE CLI11::CLI11 PkgConfig::LIBAV opencv_imgproc nlohmann_json::nlohmann_json)

add_executable(retarget main.cc)
retarget_target(retarget)
target_link_libraries(retarget PRIVATE retarget_app)
add_dependencies(retarget retarget_compiled_shape_model)
set_target_properties(retarget PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
