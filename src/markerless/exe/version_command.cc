#include <Eigen/Core>
#include <CLI/CLI.hpp>

#include <cstdio>

#include "markerless/exe/commands.h"

namespace markerless {

int RunVersion(int argc, char** argv) {
  CLI::App app("Print the version of markerless and of the libraries it was built with.",
               "markerless version");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  std::printf("markerless 0.1.0 (Eigen %d.%d.%d, C++%ld)\n", EIGEN_WORLD_VERSION,
              EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION, __cplusplus / 100 % 100);
  return 0;
}

}  // namespace markerless
