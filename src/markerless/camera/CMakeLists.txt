# Camera models and projection.
markerless_add_library(camera
  SOURCES camera.cc rig.cc
  PUBLIC_LINK markerless_geometry Eigen3::Eigen)

# The OpenCV reference (cv::projectPoints) is linked into the test only.
markerless_add_test(camera camera_test SOURCES camera_test.cc LINK markerless_camera opencv::calib3d opencv::core)
markerless_add_test(camera rig_test SOURCES rig_test.cc LINK markerless_camera)
