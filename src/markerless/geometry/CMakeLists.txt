markerless_add_library(geometry
  SOURCES rotation.cc
  PUBLIC_LINK Eigen3::Eigen markerless_util)

markerless_add_test(geometry rotation_test SOURCES rotation_test.cc LINK markerless_geometry)
