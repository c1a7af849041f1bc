#include "sortlast/render/camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace sortlast {

Vec3d operator+(const Vec3d& a, const Vec3d& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3d operator-(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3d operator*(double s, const Vec3d& a) { return {s * a[0], s * a[1], s * a[2]}; }
double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3d normalize(const Vec3d& a) {
  const double l = std::sqrt(dot(a, a));
  return l > 0 ? (1.0 / l) * a : a;
}

Vec3d VolumeFrame::centre() const {
  Vec3d c;
  for (int a = 0; a < 3; ++a) c[a] = 0.5 * static_cast<double>(dims[a] - 1);
  return c;
}
Vec3d VolumeFrame::to_voxel(const Vec3d& world) const {
  const Vec3d c = centre();
  return {world[0] / spacing[0] + c[0], world[1] / spacing[1] + c[1], world[2] / spacing[2] + c[2]};
}
Vec3d VolumeFrame::to_world(const Vec3d& voxel) const {
  const Vec3d c = centre();
  return {(voxel[0] - c[0]) * spacing[0], (voxel[1] - c[1]) * spacing[1], (voxel[2] - c[2]) * spacing[2]};
}
Vec3d VolumeFrame::direction_to_voxel(const Vec3d& d) const {
  return {d[0] / spacing[0], d[1] / spacing[1], d[2] / spacing[2]};
}
double VolumeFrame::radius() const {
  Vec3d e;
  for (int a = 0; a < 3; ++a) e[a] = static_cast<double>(std::max<std::int64_t>(dims[a] - 1, 0)) * spacing[a];
  return 0.5 * std::sqrt(dot(e, e));
}

void Camera::ray(std::int64_t x, std::int64_t y, Vec3d& origin, Vec3d& direction) const {
  const double sx = (2.0 * (static_cast<double>(x) + 0.5) / static_cast<double>(width) - 1.0) * half_width;
  const double sy = (1.0 - 2.0 * (static_cast<double>(y) + 0.5) / static_cast<double>(height)) * half_height;
  if (perspective) {
    origin = position;
    direction = normalize(forward + sx * right + sy * up);
  } else {
    origin = position + sx * right + sy * up;
    direction = forward;
  }
}

bool Camera::project(const Vec3d& world, double& px, double& py) const {
  const Vec3d rel = world - position;
  double sx = dot(rel, right), sy = dot(rel, up);
  if (perspective) {
    const double depth = dot(rel, forward);
    if (depth <= 1e-9) return false;
    sx /= depth;
    sy /= depth;
  }
  px = (sx / half_width + 1.0) * 0.5 * static_cast<double>(width);
  py = (1.0 - sy / half_height) * 0.5 * static_cast<double>(height);
  return true;
}

namespace {

void set_basis(Camera& c, const Vec3d& forward, const Vec3d& up_hint) {
  c.forward = normalize(forward);
  if (dot(c.forward, c.forward) == 0) throw std::invalid_argument("camera direction is zero");
  Vec3d up = up_hint;
  // Fall back to another up when the hint is (nearly) parallel to the view.
  if (std::fabs(dot(normalize(up), c.forward)) > 0.999) up = std::fabs(c.forward[1]) < 0.9 ? Vec3d{0, 1, 0} : Vec3d{1, 0, 0};
  c.right = normalize(cross(c.forward, up));
  c.up = cross(c.right, c.forward);
}

void check_size(std::int64_t width, std::int64_t height) {
  if (width < 1 || height < 1) throw std::invalid_argument("image size must be at least 1x1");
}

}  // namespace

Camera orthographic_camera(const Vec3d& target, const Vec3d& forward, const Vec3d& up_hint,
                           double half_width, double back, std::int64_t width, std::int64_t height) {
  check_size(width, height);
  Camera c;
  c.perspective = false;
  set_basis(c, forward, up_hint);
  c.position = target - back * c.forward;
  c.width = width;
  c.height = height;
  c.half_width = half_width;
  c.half_height = half_width * static_cast<double>(height) / static_cast<double>(width);
  return c;
}

Camera perspective_camera(const Vec3d& eye, const Vec3d& target, const Vec3d& up_hint,
                          double fov_degrees, std::int64_t width, std::int64_t height) {
  check_size(width, height);
  if (!(fov_degrees > 0 && fov_degrees < 179)) throw std::invalid_argument("field of view must be in (0, 179) degrees");
  Camera c;
  c.perspective = true;
  set_basis(c, target - eye, up_hint);
  c.position = eye;
  c.width = width;
  c.height = height;
  c.half_width = std::tan(fov_degrees * std::numbers::pi / 360.0);
  c.half_height = c.half_width * static_cast<double>(height) / static_cast<double>(width);
  return c;
}

Vec3d view_forward(const ViewSpec& view) {
  const double az = view.azimuth * std::numbers::pi / 180.0;
  const double el = view.elevation * std::numbers::pi / 180.0;
  return {-std::sin(az) * std::cos(el), -std::cos(az) * std::cos(el), -std::sin(el)};
}

Vec3d rays_along(std::span<const ViewSpec> views) {
  Vec3d along{0, 0, 0};
  for (const ViewSpec& v : views) {
    const Vec3d d = view_forward(v);
    for (int a = 0; a < 3; ++a) along[a] = std::max(along[a], std::fabs(d[a]));
  }
  return along;
}

Camera make_camera(const ViewSpec& view, const VolumeFrame& frame, std::int64_t width,
                   std::int64_t height) {
  if (!(view.zoom > 0) || !std::isfinite(view.zoom)) throw std::invalid_argument("--zoom must be a positive number");
  if (!std::isfinite(view.azimuth) || !std::isfinite(view.elevation))
    throw std::invalid_argument("--azimuth and --elevation must be finite");
  // The eye sits at `toward_eye` from the centre and looks back at it.
  const Vec3d forward = view_forward(view);
  const Vec3d toward_eye = -1.0 * forward;
  const double r = std::max(frame.radius(), 1e-6);
  const double aspect = static_cast<double>(height) / static_cast<double>(width);
  // Fit the projected corners of the domain (with a 2% margin) into the image at zoom 1.
  Vec3d half_extent;
  for (int a = 0; a < 3; ++a) half_extent[a] = 0.5 * static_cast<double>(std::max<std::int64_t>(frame.dims[a] - 1, 0)) * frame.spacing[a];
  const auto fit = [&](const Camera& c) {
    double need = 1e-9;
    for (int corner = 0; corner < 8; ++corner) {
      Vec3d p;
      for (int a = 0; a < 3; ++a) p[a] = (corner >> a & 1) ? half_extent[a] : -half_extent[a];
      const Vec3d rel = p - c.position;
      double sx = dot(rel, c.right), sy = dot(rel, c.up);
      if (c.perspective) {
        const double depth = dot(rel, c.forward);
        sx /= depth;
        sy /= depth;
      }
      need = std::max({need, std::fabs(sx), std::fabs(sy) / aspect});
    }
    return 1.02 * need / view.zoom;
  };
  if (!view.perspective) {
    Camera c = orthographic_camera({0, 0, 0}, forward, {0, 0, 1}, 1.0, 2 * r, width, height);
    return orthographic_camera({0, 0, 0}, forward, {0, 0, 1}, fit(c), 2 * r, width, height);
  }
  // The eye sees the bounding sphere within a 30 degree cone; the field of view then fits.
  const double distance = r / std::sin(30.0 * std::numbers::pi / 360.0);
  Camera c = perspective_camera(distance * toward_eye, {0, 0, 0}, {0, 0, 1}, 30.0, width, height);
  const double fov = 2.0 * std::atan(fit(c)) * 180.0 / std::numbers::pi;
  return perspective_camera(distance * toward_eye, {0, 0, 0}, {0, 0, 1}, std::min(fov, 170.0), width, height);
}

}  // namespace sortlast
