#include "scene.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <yaml.h>

#include "bn_constants.h"

typedef struct {
  const char* path;
  yaml_document_t doc;
} reader_t;

static int fail(const reader_t* r, const char* field, const char* format, ...) {
  va_list args;
  va_start(args, format);
  fprintf(stderr, "beaconnav-sim: %s: %s: ", r->path, field);
  vfprintf(stderr, format, args);
  fputc('\n', stderr);
  va_end(args);
  return -1;
}

static const char* scalar(yaml_node_t* node) {
  return node != NULL && node->type == YAML_SCALAR_NODE ? (const char*)node->data.scalar.value
                                                        : NULL;
}

static int number(const reader_t* r, yaml_node_t* node, const char* field, double lo, double hi,
                  double* out) {
  const char* text = scalar(node);
  if (text == NULL) return fail(r, field, "expected a number");
  char* end = NULL;
  errno = 0;
  const double value = strtod(text, &end);
  if (end == text || *end != '\0' || errno != 0 || !isfinite(value))
    return fail(r, field, "expected a number, not '%s'", text);
  if (value < lo || value > hi) return fail(r, field, "%g is outside %g..%g", value, lo, hi);
  *out = value;
  return 0;
}

static int integer(const reader_t* r, yaml_node_t* node, const char* field, long lo, long hi,
                   long* out) {
  double value = 0;
  if (number(r, node, field, (double)lo, (double)hi, &value) != 0) return -1;
  if (value != floor(value)) return fail(r, field, "expected a whole number, not %g", value);
  *out = (long)value;
  return 0;
}

static int boolean(const reader_t* r, yaml_node_t* node, const char* field, int* out) {
  const char* text = scalar(node);
  if (text != NULL && (strcmp(text, "true") == 0 || strcmp(text, "false") == 0)) {
    *out = text[0] == 't';
    return 0;
  }
  return fail(r, field, "expected true or false");
}

/* Calls visit(key, value) for each pair; refuses keys not in `allowed` (NULL-terminated). */
typedef int (*visit_fn)(reader_t* r, const char* key, yaml_node_t* value, const char* field,
                        void* ctx);

static int each_pair(reader_t* r, yaml_node_t* node, const char* field, const char* const* allowed,
                     visit_fn visit, void* ctx) {
  if (node == NULL || node->type != YAML_MAPPING_NODE) return fail(r, field, "expected a mapping");
  for (yaml_node_pair_t* pair = node->data.mapping.pairs.start; pair < node->data.mapping.pairs.top;
       ++pair) {
    const char* key = scalar(yaml_document_get_node(&r->doc, pair->key));
    if (key == NULL) return fail(r, field, "keys must be plain words");
    int known = 0;
    for (const char* const* a = allowed; *a != NULL; ++a) known = known || strcmp(*a, key) == 0;
    char sub[160];
    snprintf(sub, sizeof sub, "%s%s%s", field, field[0] ? "." : "", key);
    if (!known) return fail(r, sub, "unknown key");
    if (visit(r, key, yaml_document_get_node(&r->doc, pair->value), sub, ctx) != 0) return -1;
  }
  return 0;
}

static int sequence_length(reader_t* r, yaml_node_t* node, const char* field, int max) {
  if (node == NULL || node->type != YAML_SEQUENCE_NODE) return fail(r, field, "expected a list");
  const int n = (int)(node->data.sequence.items.top - node->data.sequence.items.start);
  if (n > max) return fail(r, field, "at most %d entries, not %d", max, n);
  return n;
}

static yaml_node_t* item(reader_t* r, yaml_node_t* sequence, int i) {
  return yaml_document_get_node(&r->doc, sequence->data.sequence.items.start[i]);
}

static int intervals(reader_t* r, yaml_node_t* node, const char* field, scene_interval_t** out,
                     int* count) {
  const int n = sequence_length(r, node, field, 100000);
  if (n < 0) return -1;
  *out = calloc((size_t)(n ? n : 1), sizeof **out);
  *count = n;
  for (int i = 0; i < n; ++i) {
    char sub[192];
    snprintf(sub, sizeof sub, "%s[%d]", field, i);
    yaml_node_t* pair = item(r, node, i);
    if (sequence_length(r, pair, sub, 2) != 2) return fail(r, sub, "expected [from_s, to_s]");
    if (number(r, item(r, pair, 0), sub, 0, 1e6, &(*out)[i].from_s) != 0) return -1;
    if (number(r, item(r, pair, 1), sub, (*out)[i].from_s, 1e6, &(*out)[i].to_s) != 0) return -1;
  }
  return 0;
}

static int visit_beacon(reader_t* r, const char* key, yaml_node_t* value, const char* field,
                        void* ctx) {
  scene_beacon_t* b = ctx;
  long id = 0, trim = 0;
  if (strcmp(key, "id") == 0) {
    if (integer(r, value, field, 1, 254, &id) != 0) return -1;
    b->id = (int)id;
    return 0;
  }
  if (strcmp(key, "x") == 0) return number(r, value, field, -1e4, 1e4, &b->x);
  if (strcmp(key, "y") == 0) return number(r, value, field, -1e4, 1e4, &b->y);
  if (strcmp(key, "theta_deg") == 0) return number(r, value, field, -360, 360, &b->theta_deg);
  if (strcmp(key, "latency_trim_us") == 0) {
    if (integer(r, value, field, -500, 500, &trim) != 0) return -1;
    b->latency_trim_us = (int)trim;
    return 0;
  }
  if (strcmp(key, "avcc_v") == 0) return number(r, value, field, 1.8, 5.5, &b->avcc_v);
  if (strcmp(key, "supply_v") == 0) return number(r, value, field, 0, 16, &b->supply_v);
  if (strcmp(key, "blocked") == 0) return intervals(r, value, field, &b->blocked, &b->n_blocked);
  return intervals(r, value, field, &b->nlos, &b->n_nlos);
}

static int visit_pose(reader_t* r, const char* key, yaml_node_t* value, const char* field,
                      void* ctx) {
  scene_pose_t* p = ctx;
  if (strcmp(key, "t") == 0) return number(r, value, field, 0, 1e6, &p->t);
  if (strcmp(key, "x") == 0) return number(r, value, field, -1e4, 1e4, &p->x);
  if (strcmp(key, "y") == 0) return number(r, value, field, -1e4, 1e4, &p->y);
  return number(r, value, field, -1e5, 1e5, &p->theta_deg);
}

static int visit_noise(reader_t* r, const char* key, yaml_node_t* value, const char* field,
                       void* ctx) {
  scene_noise_t* n = ctx;
  if (strcmp(key, "jitter_us") == 0) return number(r, value, field, 0, 1e4, &n->jitter_us);
  if (strcmp(key, "nlos_extra_us") == 0) return number(r, value, field, 0, 1e5, &n->nlos_extra_us);
  if (strcmp(key, "dropout") == 0) return number(r, value, field, 0, 1, &n->dropout);
  if (strcmp(key, "radio_loss") == 0) return number(r, value, field, 0, 1, &n->radio_loss);
  if (strcmp(key, "trigger_delay_us") == 0)
    return number(r, value, field, 0, 5000, &n->trigger_delay_us);
  if (strcmp(key, "trigger_jitter_us") == 0)
    return number(r, value, field, 0, 1000, &n->trigger_jitter_us);
  if (strcmp(key, "ring_up_us") == 0) return number(r, value, field, 0, 2000, &n->ring_up_us);
  if (strcmp(key, "detect_range_m") == 0)
    return number(r, value, field, 0, 100, &n->detect_range_m);
  if (strcmp(key, "absorption_db_per_m") == 0)
    return number(r, value, field, 0, 10, &n->absorption_db_per_m);
  if (strcmp(key, "beam_half_angle_deg") == 0)
    return number(r, value, field, 0, 180, &n->beam_half_angle_deg);
  if (strcmp(key, "echo_tail_ms") == 0) return number(r, value, field, 0, 1000, &n->echo_tail_ms);
  if (strcmp(key, "echo_tail_count") == 0) {
    long count = 0;
    if (integer(r, value, field, 0, 64, &count) != 0) return -1;
    n->echo_tail_count = (int)count;
    return 0;
  }
  if (strcmp(key, "echo_tail_gain") == 0) return number(r, value, field, 0, 10, &n->echo_tail_gain);
  return number(r, value, field, 0, 1000, &n->threshold_us_per_m);
}

static int visit_event(reader_t* r, const char* key, yaml_node_t* value, const char* field,
                       void* ctx) {
  scene_event_t* e = ctx;
  if (strcmp(key, "t") == 0) return number(r, value, field, 0, 1e6, &e->t);
  if (strcmp(key, "beacon") == 0) {
    long id = 0;
    if (integer(r, value, field, 1, 254, &id) != 0) return -1;
    e->beacon_id = (int)id;
    return 0;
  }
  if (strcmp(key, "robot") == 0) {
    int robot = 0;
    if (boolean(r, value, field, &robot) != 0) return -1;
    if (robot) e->beacon_id = 0;
    return 0;
  }
  const char* text = scalar(value);
  if (text != NULL && strcmp(text, "off") == 0) {
    e->kind = EVENT_OFF;
  } else if (text != NULL && strcmp(text, "on") == 0) {
    e->kind = EVENT_ON;
  } else if (text != NULL && strcmp(text, "hang") == 0) {
    e->kind = EVENT_HANG;
  } else {
    return fail(r, field, "expected off, on or hang");
  }
  return 0;
}

static int visit_robot(reader_t* r, const char* key, yaml_node_t* value, const char* field,
                       void* ctx) {
  scene_t* s = ctx;
  if (strcmp(key, "avcc_v") == 0) return number(r, value, field, 4.0, 5.5, &s->avcc_v);
  if (strcmp(key, "power_on_s") == 0) return number(r, value, field, 0, 10, &s->robot_on_s);
  if (strcmp(key, "height_m") == 0) return number(r, value, field, 0.01, 10, &s->robot_height_m);
  if (strcmp(key, "cover_db") == 0) return number(r, value, field, 0, 200, &s->robot_cover_db);
  if (strcmp(key, "transmitter") == 0) {
    const char* text = scalar(value);
    if (text != NULL && strcmp(text, "removed") == 0) {
      s->robot_transmitter = TRANSMITTER_REMOVED;
    } else if (text != NULL && strcmp(text, "covered") == 0) {
      s->robot_transmitter = TRANSMITTER_COVERED;
    } else if (text != NULL && strcmp(text, "fitted") == 0) {
      s->robot_transmitter = TRANSMITTER_FITTED;
    } else {
      return fail(r, field, "expected removed, covered or fitted");
    }
    return 0;
  }
  if (strcmp(key, "slot_us") == 0) {
    long slot = 0;
    if (integer(r, value, field, 0, 65000, &slot) != 0) return -1;
    s->robot_slot_us = (int)slot;
    return 0;
  }
  const int n = sequence_length(r, value, field, 8);
  if (n < 0) return -1;
  for (int i = 0; i < n; ++i) {
    long id = 0;
    if (integer(r, item(r, value, i), field, 0, 254, &id) != 0) return -1;
    s->robot_schedule[i] = (int)id;
  }
  return 0;
}

static const char* const kBeaconKeys[] = {
    "id", "x", "y", "theta_deg", "latency_trim_us", "avcc_v", "supply_v", "blocked", "nlos", NULL};
static const char* const kPoseKeys[] = {"t", "x", "y", "theta_deg", NULL};
static const char* const kNoiseKeys[] = {
    "jitter_us",           "nlos_extra_us",       "dropout",
    "radio_loss",          "trigger_delay_us",    "trigger_jitter_us",
    "threshold_us_per_m",  "ring_up_us",          "detect_range_m",
    "absorption_db_per_m", "beam_half_angle_deg", "echo_tail_ms",
    "echo_tail_count",     "echo_tail_gain",      NULL};
static const char* const kEventKeys[] = {"t", "beacon", "robot", "action", NULL};
static const char* const kRobotKeys[] = {"avcc_v",      "power_on_s", "schedule", "slot_us",
                                         "transmitter", "height_m",   "cover_db", NULL};

static int visit_top(reader_t* r, const char* key, yaml_node_t* value, const char* field,
                     void* ctx) {
  scene_t* s = ctx;
  if (strcmp(key, "temperature_c") == 0) return number(r, value, field, -40, 85, &s->temperature_c);
  if (strcmp(key, "seed") == 0) {
    long seed = 0;
    if (integer(r, value, field, 0, 2147483647L, &seed) != 0) return -1;
    s->seed = (uint64_t)seed;
    return 0;
  }
  if (strcmp(key, "format") == 0) {
    const char* text = scalar(value);
    if (text == NULL || strcmp(text, "beaconnav-scene") != 0)
      return fail(r, field, "expected beaconnav-scene");
    return 0;
  }
  if (strcmp(key, "echo_timeout_us") == 0)
    return number(r, value, field, 1000, 100000, &s->echo_timeout_us);
  if (strcmp(key, "clone_radios") == 0) return boolean(r, value, field, &s->clone_radios);
  if (strcmp(key, "noise") == 0)
    return each_pair(r, value, field, kNoiseKeys, visit_noise, &s->noise);
  if (strcmp(key, "robot") == 0) return each_pair(r, value, field, kRobotKeys, visit_robot, s);
  if (strcmp(key, "walls") == 0) {
    s->n_walls = sequence_length(r, value, field, 1000000);
    return s->n_walls < 0 ? -1 : 0;
  }
  if (strcmp(key, "beacons") == 0) {
    const int n = sequence_length(r, value, field, SCENE_MAX_BEACONS);
    if (n < 0) return -1;
    for (int i = 0; i < n; ++i) {
      char sub[64];
      snprintf(sub, sizeof sub, "beacons[%d]", i);
      scene_beacon_t* b = &s->beacons[i];
      b->avcc_v = 5.0;
      b->supply_v = 9.0;
      if (each_pair(r, item(r, value, i), sub, kBeaconKeys, visit_beacon, b) != 0) return -1;
      if (b->id == 0) return fail(r, sub, "needs an id");
      for (int j = 0; j < i; ++j)
        if (s->beacons[j].id == b->id) return fail(r, sub, "id %d is used twice", b->id);
    }
    s->n_beacons = n;
    return 0;
  }
  if (strcmp(key, "trajectory") == 0) {
    const int n = sequence_length(r, value, field, 10000000);
    if (n < 0) return -1;
    if (n == 0) return fail(r, field, "needs at least one pose");
    s->trajectory = calloc((size_t)n, sizeof *s->trajectory);
    for (int i = 0; i < n; ++i) {
      char sub[64];
      snprintf(sub, sizeof sub, "trajectory[%d]", i);
      if (each_pair(r, item(r, value, i), sub, kPoseKeys, visit_pose, &s->trajectory[i]) != 0)
        return -1;
      if (i > 0 && s->trajectory[i].t < s->trajectory[i - 1].t)
        return fail(r, sub, "t must not decrease");
    }
    s->n_trajectory = n;
    return 0;
  }
  /* events */
  const int n = sequence_length(r, value, field, SCENE_MAX_EVENTS);
  if (n < 0) return -1;
  for (int i = 0; i < n; ++i) {
    char sub[64];
    snprintf(sub, sizeof sub, "events[%d]", i);
    scene_event_t* e = &s->events[i];
    e->beacon_id = -1;
    e->t = -1;
    if (each_pair(r, item(r, value, i), sub, kEventKeys, visit_event, e) != 0) return -1;
    if (e->t < 0) return fail(r, sub, "needs t");
    if (e->beacon_id < 0) return fail(r, sub, "needs beacon: ID or robot: true");
  }
  s->n_events = n;
  return 0;
}

static const char* const kTopKeys[] = {
    "format", "temperature_c", "seed",  "beacons",      "trajectory",      "walls",
    "noise",  "events",        "robot", "clone_radios", "echo_timeout_us", NULL};

int scene_load(const char* path, scene_t* scene) {
  memset(scene, 0, sizeof *scene);
  scene->path = path;
  /* A scene that names no temperature is at the firmware's design temperature. */
  scene->temperature_c = BN_SOUND_DEFAULT_TEMPERATURE_cC / 100.0;
  scene->avcc_v = 5.0;
  scene->robot_on_s = 0.1;
  scene->echo_timeout_us = 36000.0;
  scene->robot_height_m = 0.2;
  scene->robot_cover_db = 10.0;
  scene->noise.echo_tail_count = 8;
  scene->noise.echo_tail_gain = 0.5;
  reader_t r = {.path = path};
  FILE* file = fopen(path, "rb");
  if (file == NULL) {
    fprintf(stderr, "beaconnav-sim: %s: cannot read: %s\n", path, strerror(errno));
    return -1;
  }
  yaml_parser_t parser;
  yaml_parser_initialize(&parser);
  yaml_parser_set_input_file(&parser, file);
  if (!yaml_parser_load(&parser, &r.doc)) {
    fprintf(stderr, "beaconnav-sim: %s: line %lu: %s\n", path,
            (unsigned long)parser.problem_mark.line + 1,
            parser.problem ? parser.problem : "not YAML");
    yaml_parser_delete(&parser);
    fclose(file);
    return -1;
  }
  yaml_parser_delete(&parser);
  fclose(file);
  yaml_node_t* root = yaml_document_get_root_node(&r.doc);
  int status = root == NULL ? fail(&r, "scene", "the file is empty")
                            : each_pair(&r, root, "", kTopKeys, visit_top, scene);
  if (status == 0 && scene->n_trajectory == 0)
    status = fail(&r, "trajectory", "missing (at least one robot pose)");
  yaml_document_delete(&r.doc);
  return status;
}

void scene_free(scene_t* scene) {
  for (int i = 0; i < scene->n_beacons; ++i) {
    free(scene->beacons[i].blocked);
    free(scene->beacons[i].nlos);
  }
  free(scene->trajectory);
  memset(scene, 0, sizeof *scene);
}

scene_pose_t scene_robot_pose(const scene_t* s, double t) {
  const scene_pose_t* p = s->trajectory;
  const int n = s->n_trajectory;
  if (t <= p[0].t) return p[0];
  if (t >= p[n - 1].t) return p[n - 1];
  int lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    const int mid = (lo + hi) / 2;
    if (p[mid].t <= t) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const double span = p[hi].t - p[lo].t;
  const double f = span > 0 ? (t - p[lo].t) / span : 0.0;
  scene_pose_t pose = {t, p[lo].x + f * (p[hi].x - p[lo].x), p[lo].y + f * (p[hi].y - p[lo].y),
                       p[lo].theta_deg + f * (p[hi].theta_deg - p[lo].theta_deg)};
  return pose;
}

int scene_in_intervals(const scene_interval_t* intervals, int n, double t) {
  for (int i = 0; i < n; ++i)
    if (t >= intervals[i].from_s && t < intervals[i].to_s) return 1;
  return 0;
}
