#include "binpick/rigid_transform.hpp"

#include <cmath>
#include <cstdio>

#include <Eigen/SVD>

#include "binpick/error.hpp"

namespace binpick {

Pose rigid_transform(const Mat4& m, const std::string& source, const std::string& field, double* deviation) {
  if (!m.allFinite()) throw InputError(source, field, "holds a non-finite number");
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
    throw InputError(source, field, "is not a rigid transform: its last row must be 0 0 0 1");
  const Mat3 R = m.topLeftCorner<3, 3>();
  if (R.determinant() <= 0) throw InputError(source, field, "is not a rigid transform: its rotation part is a reflection (determinant <= 0)");
  const double off = (R.transpose() * R - Mat3::Identity()).norm();
  if (off > kOrthonormalTolerance) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "is not a rigid transform: its rotation part is %.2g from orthonormal (||R^T R - I||; up to %.0e is "
                  "re-orthonormalized): a scaled or sheared matrix?",
                  off, kOrthonormalTolerance);
    throw InputError(source, field, text);
  }
  if (deviation) *deviation = off;
  Pose T = Pose::Identity();
  const Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  T.linear() = svd.matrixU() * svd.matrixV().transpose();
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

}  // namespace binpick
