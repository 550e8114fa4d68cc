# The framework: stage interfaces, Frame, options<->YAML binding, configuration loading,
# runner, logging, progress, safe output. Knows no stage.
add_library(retarget_framework
  bounded_queue.h config_loader.cc error.h frame.cc logging.cc media.h options.cc progress.cc
  runner.cc safe_output.cc stage.h text.cc yaml_document.cc)
retarget_target(retarget_framework)
target_include_directories(retarget_framework PUBLIC ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(retarget_framework
  PUBLIC opencv_core spdlog::spdlog fmt::fmt yaml-cpp Threads::Threads)
