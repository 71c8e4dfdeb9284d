// Area-weighted vertex normals of a triangle mesh.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace markerless {

// Per vertex, the sum over its triangles (a, b, c) of (b - a) x (c - a): twice the area times
// the outward normal for counter-clockwise triangles. Unnormalised (zero for unused vertices);
// computed in double precision whatever the vertices' scalar type.
template <typename Scalar>
std::vector<Eigen::Vector3d> AreaWeightedVertexNormalSums(
    const std::vector<Eigen::Matrix<Scalar, 3, 1>>& vertices,
    const std::vector<Eigen::Vector3i>& triangles) {
  std::vector<Eigen::Vector3d> normals(vertices.size(), Eigen::Vector3d::Zero());
  for (const Eigen::Vector3i& t : triangles) {
    const Eigen::Vector3d a = vertices[t[0]].template cast<double>();
    const Eigen::Vector3d face = (vertices[t[1]].template cast<double>() - a)
                                     .cross(vertices[t[2]].template cast<double>() - a);
    for (int k = 0; k < 3; ++k) normals[t[k]] += face;
  }
  return normals;
}

}  // namespace markerless
