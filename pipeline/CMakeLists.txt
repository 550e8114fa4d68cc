# The framework: stage interfaces, Frame, options<->YAML binding, configuration loading,
# runner, logging, progress, safe output. Knows no stage.
add_library(retarget_framework
  bounded_queue.h config_loader.cc error.h frame.cc image_io.cc logging.cc media.h options.cc progress.cc
  runner.cc safe_output.cc stage.h text.cc yaml_document.cc)
retarget_target(retarget_framework)
target_include_directories(retarget_framework PUBLIC ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(retarget_framework
  PUBLIC opencv_core spdlog::spdlog fmt::fmt yaml-cpp Threads::Threads PRIVATE ${CMAKE_DL_LIBS})
# OpenCV's image codecs are loaded on first use (image_io.h), not linked.
target_compile_definitions(retarget_framework PRIVATE
  RETARGET_IMGCODECS_LIBRARY="$<TARGET_SONAME_FILE_NAME:opencv_imgcodecs>")
