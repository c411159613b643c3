#include <gtest/gtest.h>

#include <cmath>

#include "cffdi/error.h"
#include "cffdi/landmarks.h"

namespace {

using cffdi::LandmarkMap;
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3>;

TEST(Landmarks, MapValidatesItsInput) {
  Points p = Points::Zero(2, 3), n(2, 3);
  n << 0, 0, 1, 0, 1, 0;
  const Eigen::VectorXd a = Eigen::VectorXd::Constant(2, 0.5);
  EXPECT_NO_THROW(LandmarkMap(p, n, a));
  EXPECT_THROW(LandmarkMap(p, n.topRows(1), a), cffdi::InvalidArgument);
  EXPECT_THROW(LandmarkMap(p, n, a.head(1)), cffdi::InvalidArgument);
  Points bad = p;
  bad(1, 2) = std::nan("");
  EXPECT_THROW(LandmarkMap(bad, n, a), cffdi::InvalidArgument);
  Points long_normal = n;
  long_normal(0, 2) = 1.0 + 1e-5;
  EXPECT_THROW(LandmarkMap(p, long_normal, a), cffdi::InvalidArgument);
  Points almost = n;
  almost(0, 2) = 1.0 + 5e-7;
  const LandmarkMap m(p, almost, a);
  EXPECT_NEAR(m.normals.row(0).norm(), 1.0, 1e-15);
  for (const double bad_albedo : {0.0, -0.1, 1.0001}) {
    Eigen::VectorXd b = a;
    b[1] = bad_albedo;
    EXPECT_THROW(LandmarkMap(p, n, b), cffdi::InvalidArgument) << bad_albedo;
  }
  Eigen::VectorXd one = a;
  one[0] = 1.0;
  EXPECT_NO_THROW(LandmarkMap(p, n, one));
  EXPECT_EQ(LandmarkMap(Points(0, 3), Points(0, 3), Eigen::VectorXd(0)).size(), 0);
}

TEST(Landmarks, DetectionConfigValidatesTheViewAngle) {
  cffdi::GeometricDetectionConfig c;
  EXPECT_EQ(c.max_view_angle_rad, cffdi::kDefaultMaxViewAngleRad);
  EXPECT_NO_THROW(c.validate());
  for (const double bad : {0.0, -0.1, M_PI + 1e-9, std::nan("")}) {
    c.max_view_angle_rad = bad;
    EXPECT_THROW(c.validate(), cffdi::InvalidArgument) << bad;
  }
}

}  // namespace
