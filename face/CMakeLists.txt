# The shared face domain: points, head angles, the layout of a markup, the per-frame face
# results the stages hand on.
add_library(retarget_face points.cc head_pose.cc face_layout.cc iris.cc)
retarget_target(retarget_face)
target_link_libraries(retarget_face PUBLIC opencv_core PRIVATE opencv_imgproc)
