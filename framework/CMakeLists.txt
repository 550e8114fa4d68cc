# The framework: Frame and its typed slots, the stage interfaces, the runner, the options
# tables and the configuration loader, logging and the progress line. Knows no stage and no
# face.
add_library(retarget_framework config_loader.cc frame.cc frame_range.cc logging.cc progress.cc
  runner.cc)
retarget_target(retarget_framework)
target_link_libraries(retarget_framework PUBLIC retarget_base opencv_core spdlog::spdlog fmt::fmt
  yaml-cpp Threads::Threads)
