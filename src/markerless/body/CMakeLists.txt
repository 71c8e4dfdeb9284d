markerless_add_library(body
  SOURCES skeleton.cc kinematics.cc humanoid.cc dof_layout.cc body_model.cc builtin_motion.cc
  PUBLIC_LINK markerless_geometry Eigen3::Eigen)

markerless_add_test(body kinematics_test SOURCES kinematics_test.cc LINK markerless_body)
markerless_add_test(body builtin_motion_test SOURCES builtin_motion_test.cc LINK markerless_body)
