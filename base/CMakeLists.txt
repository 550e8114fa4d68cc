# The base: errors, text helpers, safe output files, JSON and the reader of users' YAML, the
# stream's plain description. Knows no frame, no stage and no face.
add_library(retarget_base fingerprint.cc install_paths.cc safe_output.cc text.cc yaml_document.cc)
retarget_target(retarget_base)
target_link_libraries(retarget_base PUBLIC fmt::fmt yaml-cpp nlohmann_json::nlohmann_json)
