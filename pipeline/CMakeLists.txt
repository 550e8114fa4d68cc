# The pipeline: Frame and its typed slots, the stage interfaces, the runner, the options
# tables and the configuration loader, logging and the progress line. Knows no stage and no
# face.
add_library(retarget_pipeline config_loader.cc frame.cc frame_range.cc logging.cc progress.cc
  runner.cc)
retarget_target(retarget_pipeline)
target_link_libraries(retarget_pipeline PUBLIC retarget_base opencv_core spdlog::spdlog fmt::fmt
  yaml-cpp Threads::Threads)
