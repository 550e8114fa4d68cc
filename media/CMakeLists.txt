# Media I/O below the stages: FFmpeg's demuxing, decoding, encoding and muxing, audio copied
# through, photos read through FFmpeg, images written through OpenCV's codecs.
add_library(retarget_media av_util.cc media_url.cc live_packets.cc output_container.cc video_reader.cc video_writer.cc picture_colour.cc audio_remux.cc video_concat.cc
  image_file.cc image_io.cc)
retarget_target(retarget_media)
target_link_libraries(retarget_media PUBLIC retarget_base opencv_core PkgConfig::LIBAV
  PRIVATE opencv_imgproc ${CMAKE_DL_LIBS})
# OpenCV's image codecs are loaded on first use (image_io.h), not linked.
target_compile_definitions(retarget_media PRIVATE
  RETARGET_IMGCODECS_LIBRARY="$<TARGET_SONAME_FILE_NAME:opencv_imgcodecs>")
