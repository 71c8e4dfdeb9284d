# Third-party dependencies, all from Debian packages (scripts/install_dependencies.sh).
# Each module links only what it needs, PRIVATE unless its headers expose the type.
# The installed MarkerlessConfig.cmake finds the same packages (markerless_install_package):
# MARKERLESS_FIND_ARGS_<Package> are the arguments it adds to find_dependency(<Package>).
set(MARKERLESS_FIND_ARGS_Eigen3 3.3 NO_MODULE)
set(MARKERLESS_FIND_ARGS_nlohmann_json 3)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(assimp REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)
# yaml-cpp (libyaml-cpp-dev): io/calibration_io.cc reads OpenCV FileStorage text with it (its
# target has no namespace: markerless_install_package names it in the package by hand).
find_package(yaml-cpp REQUIRED)
# toml++ (libtomlplusplus-dev) is used header-only by io/toml_reader.cc alone, so only its
# include folder is needed (nothing of it reaches the installed package's interface).
find_path(TOMLPLUSPLUS_INCLUDE_DIR toml++/toml.h REQUIRED)
if(MARKERLESS_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(MARKERLESS_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# OpenCV: Debian splits it into per-module -dev packages that ship no CMake config,
# so the few modules we use are found directly and wrapped as imported targets.
# `video` is linked only by the segmentation benchmark (OpenCV's MOG2, the comparison peer).
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
# MarkerlessConfig.cmake.in recreates the targets that installed libraries link the same way.
foreach(module core imgproc imgcodecs videoio calib3d video)
  find_library(OPENCV_${module}_LIBRARY NAMES opencv_${module} REQUIRED)
  add_library(opencv::${module} UNKNOWN IMPORTED)
  set_target_properties(opencv::${module} PROPERTIES
    IMPORTED_LOCATION "${OPENCV_${module}_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${OPENCV_INCLUDE_DIR}")
endforeach()
