// Cameras in world coordinates. A volume's world frame has its origin at the centre of the
// domain and one unit per millimetre (or whatever the spacing means): voxel coordinate v maps to
// (v - (dims - 1) / 2) * spacing.
#pragma once

#include <cstdint>
#include <span>

#include "sortlast/volume/volume.hpp"

namespace sortlast {

// Vector arithmetic on Vec3d, for camera and ray set-up.
Vec3d operator+(const Vec3d& a, const Vec3d& b);
Vec3d operator-(const Vec3d& a, const Vec3d& b);
Vec3d operator*(double s, const Vec3d& a);
double dot(const Vec3d& a, const Vec3d& b);
Vec3d cross(const Vec3d& a, const Vec3d& b);
Vec3d normalize(const Vec3d& a);  // a itself when its length is 0

// The volume's placement: voxel <-> world.
struct VolumeFrame {
  Dims3 dims{0, 0, 0};
  Vec3d spacing{1, 1, 1};

  // Conversions between voxel coordinates and world coordinates (see the top of this file).
  Vec3d centre() const;                    // voxel coordinates of the world origin
  Vec3d to_voxel(const Vec3d& world) const;
  Vec3d to_world(const Vec3d& voxel) const;
  Vec3d direction_to_voxel(const Vec3d& world_direction) const;  // not normalised
  double radius() const;                   // half the diagonal of the domain, world units
};

struct Camera {
  bool perspective = false;
  Vec3d position{0, 0, 0};  // eye (perspective) or centre of the image plane (orthographic)
  Vec3d forward{0, 1, 0}, right{1, 0, 0}, up{0, 0, 1};  // orthonormal; forward = view direction
  double half_width = 1, half_height = 1;  // orthographic: world units; perspective: tangents
  std::int64_t width = 1, height = 1;      // pixels

  // The ray through the centre of pixel (x, y) (row 0 at the top): origin and unit direction.
  void ray(std::int64_t x, std::int64_t y, Vec3d& origin, Vec3d& direction) const;
  // Projects a world point to continuous pixel coordinates; false when it is not in front of a
  // perspective eye.
  bool project(const Vec3d& world, double& px, double& py) const;
};

// An orthographic camera looking along `forward` at `target`, its image plane `half_width`
// world units wide each side of the centre (half height follows the pixel aspect), placed
// `back` units before the target.
Camera orthographic_camera(const Vec3d& target, const Vec3d& forward, const Vec3d& up_hint,
                           double half_width, double back, std::int64_t width, std::int64_t height);

// A perspective camera at `eye` looking at `target` with a horizontal field of view of
// `fov_degrees`.
Camera perspective_camera(const Vec3d& eye, const Vec3d& target, const Vec3d& up_hint,
                          double fov_degrees, std::int64_t width, std::int64_t height);

// What --azimuth, --elevation, --zoom and --perspective mean: the eye orbits the volume's
// centre; azimuth 0, elevation 0 puts the eye on the +y side looking along -y (the CT head's
// face) with +z up; azimuth turns the eye about z (90: from +x), elevation raises it towards
// +z. At zoom 1 the projected corners of the domain just fit the image (2% margin); zoom Z
// magnifies Z times. The perspective eye stays outside the volume at a distance where its
// bounding sphere fills a 30 degree cone; zoom narrows the field of view.
struct ViewSpec {
  double azimuth = 0, elevation = 0, zoom = 1;
  bool perspective = false;
};
// The unit direction the eye of `view` looks along (physical axes, the volume's), as make_camera
// places it; for a perspective view, the direction of the central ray.
Vec3d view_forward(const ViewSpec& view);

// The largest |component| on each axis of view_forward over `views`: how far their rays run
// along each axis, for KdTree::build (the perspective rays' spread about the centre is left out).
Vec3d rays_along(std::span<const ViewSpec> views);

Camera make_camera(const ViewSpec& view, const VolumeFrame& frame, std::int64_t width,
                   std::int64_t height);

}  // namespace sortlast
