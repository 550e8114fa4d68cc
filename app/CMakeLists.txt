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

# Installed as Debian tools are: the executable, the man page made from its --help, the docs.
include(GNUInstallDirs)
install(TARGETS retarget RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(man_page ${PROJECT_BINARY_DIR}/generated/retarget.1)
add_custom_command(OUTPUT ${man_page}.gz
  COMMAND ${CMAKE_COMMAND} -DRETARGET=$<TARGET_FILE:retarget> -DVERSION=${PROJECT_VERSION}
    -DOUT=${man_page} -P ${PROJECT_SOURCE_DIR}/cmake/man_page.cmake
  COMMAND gzip -9nf ${man_page}
  DEPENDS retarget ${PROJECT_SOURCE_DIR}/cmake/man_page.cmake
  COMMENT "The man page from retarget --help" VERBATIM)
add_custom_target(retarget_man_page ALL DEPENDS ${man_page}.gz)
install(FILES ${man_page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
install(FILES ${PROJECT_SOURCE_DIR}/config/default.yaml DESTINATION ${CMAKE_INSTALL_DATADIR}/retarget)
