#include "acoustics.h"

#include <math.h>

double acoustic_beam_gain(const scene_noise_t* noise, double off_axis_deg) {
  if (noise->beam_half_angle_deg <= 0) return 1.0;
  const double u = off_axis_deg / noise->beam_half_angle_deg;
  return exp2(-u * u);
}

double acoustic_amplitude(const scene_noise_t* noise, double path_m, double gain) {
  if (noise->detect_range_m <= 0) return INFINITY;
  const double r0 = noise->detect_range_m;
  const double r = path_m > 0.01 ? path_m : 0.01;
  const double absorption_db = noise->absorption_db_per_m * (r - r0);
  return gain * (r0 / r) * pow(10.0, -absorption_db / 20.0);
}

double acoustic_off_axis_deg(double x0, double y0, double theta_deg, double x1, double y1) {
  const double bearing_deg = atan2(y1 - y0, x1 - x0) * 180.0 / M_PI;
  double off = fmod(bearing_deg - theta_deg, 360.0);
  if (off > 180.0) off -= 360.0;
  if (off < -180.0) off += 360.0;
  return off;
}
