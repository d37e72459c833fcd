/* The amplitude side of the scene's acoustics (README.md, "SRF04 model"): how strong a sound
 * is when it reaches the robot's receiver, in units of the SRF04's detection threshold. Pure
 * functions of the scene's noise settings; sim.c decides when sounds arrive. */
#ifndef BN_SIM_ACOUSTICS_H
#define BN_SIM_ACOUSTICS_H

#include "scene.h"

/* The beacon transducer's relative amplitude off its axis: 2^-(angle / half_angle)^2, a
 * Gaussian main lobe that halves at `beam_half_angle_deg`; 1 when that is 0 (omnidirectional). */
double acoustic_beam_gain(const scene_noise_t* noise, double off_axis_deg);

/* Peak amplitude of a sound that has travelled `path_m` from an SRF04 transmitter, with
 * `gain` for the beam, a reflection or a cover: spherical spreading and air absorption,
 * 1.0 on axis at `detect_range_m`. INFINITY when the scene has no amplitude model
 * (detect_range_m = 0). */
double acoustic_amplitude(const scene_noise_t* noise, double path_m, double gain);

/* The angle (degrees, -180..180) between a transducer facing `theta_deg` at (x0, y0) and the
 * direction to (x1, y1). */
double acoustic_off_axis_deg(double x0, double y0, double theta_deg, double x1, double y1);

#endif /* BN_SIM_ACOUSTICS_H */
