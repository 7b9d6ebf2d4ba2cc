// Points and vectors of the ground station's planning, in the world frame (ENU, metres).
#pragma once

#include <cmath>

namespace swarm::gs {

struct Point3 {
  double x = 0, y = 0, z = 0;
};

inline Point3 operator+(Point3 a, Point3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Point3 operator-(Point3 a, Point3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Point3 operator*(double k, Point3 a) { return {k * a.x, k * a.y, k * a.z}; }
inline double norm(Point3 a) { return std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z); }
inline double distance(Point3 a, Point3 b) { return norm(a - b); }
inline Point3 lerp(Point3 a, Point3 b, double s) { return a + s * (b - a); }
// Rotation about the vertical axis by yaw_rad (counter-clockwise seen from above).
inline Point3 rotate_z(Point3 a, double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  return {c * a.x - s * a.y, s * a.x + c * a.y, a.z};
}

}  // namespace swarm::gs
