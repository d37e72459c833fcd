/* The scene file (YAML, README.md has the format): what the simulated world looks like to the
 * boards. Written by `beaconnav simulate --scene-out` from the one simulated world
 * (host/beaconnav/sim, beaconnav.geometry for line of sight and coverage), or by hand. The
 * simulator evaluates only what the scene says: it has no geometry of its own beyond the
 * distance between two points. */
#ifndef BN_SIM_SCENE_H
#define BN_SIM_SCENE_H

#include <stdint.h>

#define SCENE_MAX_BEACONS 16
#define SCENE_MAX_EVENTS 64

typedef struct {
  double t, x, y, theta_deg;
} scene_pose_t;

typedef struct {
  double from_s, to_s;
} scene_interval_t;

typedef struct {
  int id;
  double x, y, theta_deg;
  int latency_trim_us;       /* sent with the beacon's BEACON_CONFIG */
  double avcc_v;             /* the beacon's AVCC (its ADC reference; 5 V from the regulator) */
  double supply_v;           /* RAW, seen on A0 through the 20k/10k divider */
  scene_interval_t* blocked; /* the burst does not reach the receiver (wall, beam, coverage) */
  int n_blocked;
  scene_interval_t* nlos; /* it arrives by a longer path: + noise.nlos_extra_us */
  int n_nlos;
} scene_beacon_t;

typedef enum { EVENT_OFF, EVENT_ON, EVENT_HANG } scene_event_kind_t;

typedef struct {
  double t;
  scene_event_kind_t kind;
  int beacon_id; /* 0: the robot */
} scene_event_t;

typedef struct {
  double jitter_us;          /* Gaussian sigma of each arrival */
  double nlos_extra_us;      /* added to arrivals inside a beacon's nlos intervals */
  double dropout;            /* probability that a burst is not detected */
  double radio_loss;         /* probability that one receiver misses one packet */
  double trigger_delay_us;   /* SRF04: TRIG falling edge to the burst (the PIC's delay) */
  double trigger_jitter_us;  /* SRF04: sigma of that delay */
  double threshold_us_per_m; /* SRF04: detection delay growing with range (weaker echo) */
  /* Amplitudes (srf04.h): 0 = off, every sound is detected at its arrival. */
  double ring_up_us;          /* SRF04 receiver envelope time constant */
  double detect_range_m;      /* on-axis distance at which a beacon's burst just reaches the
                                 threshold (0: no amplitude model) */
  double absorption_db_per_m; /* air absorption at 40 kHz */
  double beam_half_angle_deg; /* beacon transducer: off-axis angle of half amplitude (-6 dB) */
  double echo_tail_ms;        /* room reverberation: decay time of the reflections */
  int echo_tail_count;        /* reflections per burst */
  double echo_tail_gain;      /* first reflection's amplitude relative to the direct sound */
} scene_noise_t;

typedef enum { TRANSMITTER_REMOVED, TRANSMITTER_COVERED, TRANSMITTER_FITTED } scene_transmitter_t;

typedef struct {
  const char* path;
  double temperature_c;
  double avcc_v;     /* the robot's AVCC (USB-powered: 4.6-5.1 V) */
  double robot_on_s; /* the robot is powered this long after the beacons */
  /* The robot SRF04's transmitter: desoldered (the build guide), covered with foam, or left. */
  scene_transmitter_t robot_transmitter;
  double robot_height_m; /* its transducers above the floor (the floor echo's path: 2 h) */
  double robot_cover_db; /* a cover's attenuation of the leaking burst */
  double echo_timeout_us;
  int clone_radios; /* every radio is an Si24R1-style clone */
  uint64_t seed;
  int robot_schedule[8]; /* sent as CONFIG once the robot is up; all 0 = the stored schedule */
  int robot_slot_us;
  scene_beacon_t beacons[SCENE_MAX_BEACONS];
  int n_beacons;
  scene_pose_t* trajectory;
  int n_trajectory;
  int n_walls; /* read only to say they are not evaluated here */
  scene_noise_t noise;
  scene_event_t events[SCENE_MAX_EVENTS];
  int n_events;
} scene_t;

/* Loads and checks the scene; on any error prints one line naming the file and the field and
 * returns -1. */
int scene_load(const char* path, scene_t* scene);
void scene_free(scene_t* scene);

/* The robot's pose at t (linear between trajectory points, held before the first and after the
 * last). */
scene_pose_t scene_robot_pose(const scene_t* scene, double t);
int scene_in_intervals(const scene_interval_t* intervals, int n, double t);

#endif /* BN_SIM_SCENE_H */
