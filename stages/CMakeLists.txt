# One library per stage folder: pure algorithm files (which know nothing of pipeline/) plus
# a thin *_stage adapter that puts them behind the pipeline's interfaces.

# Decoding and encoding: the media library behind the source and stage interfaces.
add_library(retarget_decode decode/decode_stage.cc)
retarget_target(retarget_decode)
target_link_libraries(retarget_decode PUBLIC retarget_pipeline retarget_media)

add_library(retarget_encode encode/encode_stage.cc)
retarget_target(retarget_encode)
target_link_libraries(retarget_encode PUBLIC retarget_pipeline retarget_media)

# The subject rig: .pts I/O, pose bases, head angles (shared by render, fit, orient and
# synthesize).
add_library(retarget_rig rig/pts_io.cc rig/pose_basis.cc rig/factorization.cc rig/triangulation.cc rig/rig.cc rig/mean_face.cc rig/rig_model.cc)
retarget_target(retarget_rig)
target_link_libraries(retarget_rig PUBLIC retarget_face retarget_base opencv_core
  PRIVATE retarget_media opencv_imgproc)

# Synthesis: blending weights and the blended triangle-wise texture mapping.
add_library(retarget_synthesize synthesize/blend_weights.cc synthesize/texture_mapper.cc
  synthesize/face_synthesizer.cc synthesize/iris_painter.cc synthesize/lid_painter.cc
  synthesize/synthesize_stage.cc)
retarget_target(retarget_synthesize)
target_link_libraries(retarget_synthesize PUBLIC retarget_rig opencv_core PRIVATE opencv_imgproc)

# Compositing the synthesized face into a reference image.
add_library(retarget_composite composite/compositor.cc composite/face_masks.cc
  composite/skin_colour.cc composite/work_scale.cc composite/tone.cc composite/grain.cc
  composite/brows.cc composite/covers.cc composite/glasses.cc composite/blend.cc composite/composite_stage.cc)
retarget_target(retarget_composite)
target_link_libraries(retarget_composite PUBLIC retarget_synthesize retarget_media opencv_core
  PRIVATE opencv_imgproc opencv_photo)

# Tracking: dlib's face detector and 68-point predictor, the tracker, imported tracks.
# The detector is serialized plainly at build time (tools/embed_face_detector.cc) so that a
# run does not spend most of a second decoding the copy dlib keeps entropy coded.
add_executable(retarget_embed_face_detector track/tools/embed_face_detector.cc)
target_link_libraries(retarget_embed_face_detector PRIVATE dlib::dlib)
if(RETARGET_FUZZ)
  target_link_options(retarget_embed_face_detector PRIVATE -fsanitize=fuzzer-no-link)
endif()
set(face_detector_data ${PROJECT_BINARY_DIR}/generated/frontal_face_detector_data.cc)
add_custom_command(OUTPUT ${face_detector_data}
  COMMAND retarget_embed_face_detector ${face_detector_data}
  DEPENDS retarget_embed_face_detector
  COMMENT "Serializing dlib's frontal face detector" VERBATIM)
add_library(retarget_track track/landmark_detector.cc track/shape_model.cc track/track_io.cc
  track/cnn_face_detector.cc track/face_tracker.cc track/point_fusion.cc track/posed_start.cc
  track/track_backfill.cc
  track/track_stage.cc ${face_detector_data})
retarget_target(retarget_track)
retarget_unsanitized(track/landmark_detector.cc)
target_link_libraries(retarget_track PUBLIC retarget_rig retarget_pipeline opencv_core opencv_dnn
  PRIVATE dlib::dlib opencv_imgproc opencv_video opencv_calib3d nlohmann_json::nlohmann_json)
# The landmark model compiled for mapping (track/shape_model.h), beside the build's binaries;
# the library looks for it there and falls back to reading the model file.
set(RETARGET_LANDMARK_MODEL_FILE /usr/share/dlib/shape_predictor_68_face_landmarks.dat)
set(compiled_shape_model ${PROJECT_BINARY_DIR}/generated/shape_predictor_68_face_landmarks.rtsm)
# YuNet, the CNN face detector, shipped with the project (models/yunet/README.md).
set(RETARGET_FACE_CNN_MODEL_FILE ${PROJECT_SOURCE_DIR}/models/yunet/yunet_n_640_640.onnx)
target_compile_definitions(retarget_track
  PUBLIC RETARGET_LANDMARK_MODEL_FILE="${RETARGET_LANDMARK_MODEL_FILE}"
  PUBLIC RETARGET_FACE_CNN_MODEL_FILE="${RETARGET_FACE_CNN_MODEL_FILE}"
  PRIVATE RETARGET_COMPILED_SHAPE_MODEL="${compiled_shape_model}")
add_executable(retarget_compile_shape_model track/tools/compile_shape_model.cc)
retarget_target(retarget_compile_shape_model)
target_link_libraries(retarget_compile_shape_model PRIVATE retarget_track)
if(RETARGET_FUZZ)
  target_link_options(retarget_compile_shape_model PRIVATE -fsanitize=fuzzer-no-link)
endif()
add_custom_command(OUTPUT ${compiled_shape_model}
  COMMAND retarget_compile_shape_model ${RETARGET_LANDMARK_MODEL_FILE} ${compiled_shape_model}
  DEPENDS retarget_compile_shape_model ${RETARGET_LANDMARK_MODEL_FILE}
  COMMENT "Compiling dlib's 68-point landmark model for mapping" VERBATIM)
add_custom_target(retarget_compiled_shape_model ALL DEPENDS ${compiled_shape_model})
# Installed beside the executable's place (base/install_paths.h), where it finds them.
include(GNUInstallDirs)
install(FILES ${compiled_shape_model} DESTINATION ${CMAKE_INSTALL_DATADIR}/retarget)
install(FILES ${PROJECT_SOURCE_DIR}/models/yunet/yunet_n_640_640.onnx
  ${PROJECT_SOURCE_DIR}/models/yunet/LICENSE ${PROJECT_SOURCE_DIR}/models/yunet/README.md
  DESTINATION ${CMAKE_INSTALL_DATADIR}/retarget/models/yunet)

# The per-frame fit of pose coefficients and expression weights (Ceres).
add_library(retarget_fit fit/expression_transfer.cc fit/frame_fitter.cc fit/expression_track.cc
  fit/fit_stage.cc fit/gaze_follower.cc fit/online_rest.cc fit/point_completion.cc)
retarget_target(retarget_fit)
target_link_libraries(retarget_fit PUBLIC retarget_rig retarget_pipeline
  PRIVATE Ceres::ceres opencv_calib3d)

# Orientation per frame for blending, culling, depth order and the report.
add_library(retarget_orient orient/head_orientation.cc orient/orient_stage.cc)
retarget_target(retarget_orient)
target_link_libraries(retarget_orient PUBLIC retarget_rig retarget_pipeline)
