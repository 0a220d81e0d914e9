#include "mesh/synthetic.h"

#include <cmath>
#include <map>

#include "common/error.h"

namespace shellspline::mesh {
namespace {

struct Vec3 {
  double x, y, z;
};

/// An octahedral sphere: each octant face of the octahedron split into n^2 triangles, vertices
/// shared along the octant seams, projected to the unit sphere.
void octahedral_sphere(int n, std::vector<Vec3>& points, std::vector<std::uint32_t>& faces) {
  std::map<std::tuple<long, long, long>, std::uint32_t> index_of;
  const auto vertex = [&](long a, long b, long c, int sx, int sy, int sz) {
    // (a, b, c) are lattice coordinates with a + b + c = n on the octant (sx, sy, sz).
    const std::tuple<long, long, long> key{sx * a, sy * b, sz * c};
    const auto found = index_of.find(key);
    if (found != index_of.end()) return found->second;
    const double x = sx * static_cast<double>(a), y = sy * static_cast<double>(b),
                 z = sz * static_cast<double>(c);
    const double norm = std::sqrt(x * x + y * y + z * z);
    points.push_back({x / norm, y / norm, z / norm});
    const auto index = static_cast<std::uint32_t>(points.size() - 1);
    index_of.emplace(key, index);
    return index;
  };
  for (int octant = 0; octant < 8; ++octant) {
    const int sx = octant & 1 ? -1 : 1, sy = octant & 2 ? -1 : 1, sz = octant & 4 ? -1 : 1;
    const bool flip = sx * sy * sz < 0;  // mirrored octants reverse the orientation
    const auto add = [&](std::uint32_t p, std::uint32_t q, std::uint32_t r) {
      if (flip) std::swap(q, r);
      faces.insert(faces.end(), {p, q, r});
    };
    for (long i = 0; i < n; ++i)
      for (long j = 0; j < n - i; ++j) {
        // Row i (a = n - i - j ... ), triangle pointing "up" and, when it fits, "down".
        const long c = i;
        const std::uint32_t p = vertex(n - c - j, j, c, sx, sy, sz);
        const std::uint32_t q = vertex(n - c - j - 1, j + 1, c, sx, sy, sz);
        const std::uint32_t r = vertex(n - c - j - 1, j, c + 1, sx, sy, sz);
        add(p, q, r);
        if (j + 1 < n - i) {
          const std::uint32_t s = vertex(n - c - j - 2, j + 1, c + 1, sx, sy, sz);
          add(q, s, r);
        }
      }
  }
}

std::vector<double> flatten(const std::vector<Vec3>& points) {
  std::vector<double> flat;
  flat.reserve(3 * points.size());
  for (const Vec3& p : points) flat.insert(flat.end(), {p.x, p.y, p.z});
  return flat;
}

/// Rotates p about the axis through the origin with unit direction (ux, uy, 0) by `angle`.
Vec3 rotate_about_planar_axis(Vec3 p, double ux, double uy, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  const double along = p.x * ux + p.y * uy;
  // Component perpendicular to the axis within the plane, and the out-of-plane z.
  const double px = p.x - along * ux, py = p.y - along * uy;
  // Perpendicular direction w = z-axis x u = (-uy, ux, 0).
  const double across = -px * uy + py * ux;
  const double new_across = across * c - p.z * s;
  const double new_z = across * s + p.z * c;
  return {along * ux - new_across * uy, along * uy + new_across * ux, new_z};
}

}  // namespace

KeyframeSet ellipsoid_keyframes(int subdivision) {
  std::vector<Vec3> sphere;
  KeyframeSet set;
  octahedral_sphere(subdivision, sphere, set.faces);
  const Vec3 half_axes[3] = {{2, 1, 1}, {1, 1, 1}, {1, 2, 1}};
  for (const Vec3& axes : half_axes) {
    std::vector<Vec3> pose;
    for (const Vec3& p : sphere) pose.push_back({axes.x * p.x, axes.y * p.y, axes.z * p.z});
    set.poses.push_back(flatten(pose));
  }
  set.times = {0, 6, 12};
  return set;
}

KeyframeSet hexagon_keyframes(int rings, double fold_angle) {
  // Step 1: the triangular lattice inside the hexagon, in axial coordinates (q, r).
  KeyframeSet set;
  std::vector<Vec3> flat;
  std::map<std::pair<int, int>, std::uint32_t> index_of;
  const double spacing = 1.0 / rings;
  for (int q = -rings; q <= rings; ++q)
    for (int r = -rings; r <= rings; ++r) {
      if (std::abs(q + r) > rings) continue;
      index_of[{q, r}] = static_cast<std::uint32_t>(flat.size());
      flat.push_back({spacing * (q + 0.5 * r), spacing * (std::sqrt(3.0) / 2.0) * r, 0.0});
    }
  // Step 2: two counterclockwise triangles per lattice cell where all corners exist.
  for (const auto& [coordinates, index] : index_of) {
    const auto [q, r] = coordinates;
    const auto a = index_of.find({q + 1, r});
    const auto b = index_of.find({q, r + 1});
    const auto c = index_of.find({q + 1, r - 1});
    if (a != index_of.end() && b != index_of.end())
      set.faces.insert(set.faces.end(), {index, a->second, b->second});
    if (c != index_of.end() && a != index_of.end())
      set.faces.insert(set.faces.end(), {index, c->second, a->second});
  }
  // Step 3: fold the half on the left of each diagonal (at 0, 60 and 120 degrees) up.
  for (int fold = 0; fold < 3; ++fold) {
    const double direction = fold * M_PI / 3.0;
    const double ux = std::cos(direction), uy = std::sin(direction);
    std::vector<Vec3> pose;
    for (const Vec3& p : flat) {
      const double side = -p.x * uy + p.y * ux;
      pose.push_back(side > 1e-12 ? rotate_about_planar_axis(p, ux, uy, fold_angle) : p);
    }
    set.poses.push_back(flatten(pose));
  }
  set.times = {0, 4, 8};
  set.period = 12;
  return set;
}

KeyframeSet bar_keyframes(int segments, int rings, double bend_angle) {
  constexpr double height = 1.0;
  constexpr double radius = 0.1;
  KeyframeSet set;
  // Step 1: the straight tube, ring by ring; alternate diagonals keep it symmetric.
  std::vector<Vec3> straight;
  for (int ring = 0; ring < rings; ++ring)
    for (int s = 0; s < segments; ++s) {
      const double phi = 2.0 * M_PI * s / segments;
      straight.push_back(
          {radius * std::cos(phi), radius * std::sin(phi), height * ring / (rings - 1)});
    }
  const auto at = [&](int ring, int s) {
    return static_cast<std::uint32_t>(ring * segments + (s % segments));
  };
  for (int ring = 0; ring + 1 < rings; ++ring)
    for (int s = 0; s < segments; ++s) {
      const std::uint32_t a = at(ring, s), b = at(ring, s + 1), c = at(ring + 1, s + 1),
                          d = at(ring + 1, s);
      if ((ring + s) % 2 == 0) {
        set.faces.insert(set.faces.end(), {a, b, c, a, c, d});
      } else {
        set.faces.insert(set.faces.end(), {a, b, d, b, c, d});
      }
    }
  for (int s = 0; s < segments; ++s) set.fixed.push_back(at(0, s));
  // Step 2: bend the centre line into a circular arc towards +x or +y.
  const auto bent = [&](bool towards_x) {
    const double arc_radius = height / bend_angle;
    std::vector<Vec3> pose;
    for (const Vec3& p : straight) {
      const double alpha = p.z / arc_radius;
      const double offset = towards_x ? p.x : p.y;  // across the bend direction
      const double other = towards_x ? p.y : p.x;
      const double lateral = arc_radius - (arc_radius - offset) * std::cos(alpha);
      const double up = (arc_radius - offset) * std::sin(alpha);
      pose.push_back(towards_x ? Vec3{lateral, other, up} : Vec3{other, lateral, up});
    }
    return pose;
  };
  set.poses = {flatten(bent(true)), flatten(straight), flatten(bent(false))};
  set.times = {0, 10, 20};
  return set;
}

KeyframeSet synthetic_keyframes(const std::string& name) {
  if (name == "ellipsoids") return ellipsoid_keyframes();
  if (name == "hexagon") return hexagon_keyframes();
  if (name == "bar") return bar_keyframes();
  throw Error(ExitCode::usage, "generate", "unknown set '" + name + "' (ellipsoids, hexagon, bar)");
}

}  // namespace shellspline::mesh
