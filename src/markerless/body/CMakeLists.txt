markerless_add_library(body
  SOURCES skeleton.cc kinematics.cc humanoid.cc dof_layout.cc body_model.cc builtin_motion.cc
    skeleton_convert.cc
    joint_map.cc tracking_layout.cc
    skinning.cc body_builders.cc
    skin_binding.cc body_proportions.cc
  PUBLIC_LINK markerless_geometry Eigen3::Eigen)

markerless_add_test(body kinematics_test SOURCES kinematics_test.cc LINK markerless_body)
markerless_add_test(body skinning_test SOURCES skinning_test.cc LINK markerless_body markerless_allocation_counter)
markerless_add_test(body body_model_test SOURCES body_model_test.cc LINK markerless_body)
markerless_add_test(body body_builders_test SOURCES body_builders_test.cc LINK markerless_body)
markerless_add_test(body joint_map_test SOURCES joint_map_test.cc LINK markerless_body)
markerless_add_test(body tracking_layout_test SOURCES tracking_layout_test.cc LINK markerless_body)
markerless_add_test(body tracking_layout_cmu_test SOURCES tracking_layout_cmu_test.cc LINK markerless_io)
markerless_add_test(body skeleton_convert_test SOURCES skeleton_convert_test.cc LINK markerless_body)
markerless_add_test(body builtin_motion_test SOURCES builtin_motion_test.cc LINK markerless_body)
markerless_add_test(body body_proportions_test SOURCES body_proportions_test.cc LINK markerless_body)
markerless_add_test(body skin_binding_test SOURCES skin_binding_test.cc LINK markerless_body)

# Benchmarks may use io (for the MakeHuman bodies); the library itself never does.
markerless_add_benchmark(body skinning_benchmark SOURCES skinning_benchmark.cc LINK markerless_body markerless_io)
