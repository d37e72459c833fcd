#include "sim_clock.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void sim_clock_init(sim_clock_t* clock) {
  memset(clock, 0, sizeof *clock);
}

void sim_clock_free(sim_clock_t* clock) {
  free(clock->heap);
  memset(clock, 0, sizeof *clock);
}

static int earlier(const sim_event_t* a, const sim_event_t* b) {
  return a->when < b->when || (a->when == b->when && a->order < b->order);
}

static void swap_events(sim_event_t* a, sim_event_t* b) {
  sim_event_t t = *a;
  *a = *b;
  *b = t;
}

static void sift_up(sim_clock_t* clock, size_t i) {
  while (i > 0) {
    size_t parent = (i - 1) / 2;
    if (!earlier(&clock->heap[i], &clock->heap[parent])) break;
    swap_events(&clock->heap[i], &clock->heap[parent]);
    i = parent;
  }
}

static void sift_down(sim_clock_t* clock, size_t i) {
  for (;;) {
    size_t left = 2 * i + 1, right = left + 1, best = i;
    if (left < clock->count && earlier(&clock->heap[left], &clock->heap[best])) best = left;
    if (right < clock->count && earlier(&clock->heap[right], &clock->heap[best])) best = right;
    if (best == i) return;
    swap_events(&clock->heap[i], &clock->heap[best]);
    i = best;
  }
}

void sim_schedule(sim_clock_t* clock, uint64_t when, sim_event_fn fire, void* target, int arg,
                  const void* data, size_t len) {
  if (clock->count == clock->capacity) {
    size_t capacity = clock->capacity ? clock->capacity * 2 : 256;
    sim_event_t* heap = realloc(clock->heap, capacity * sizeof *heap);
    if (heap == NULL) {
      fprintf(stderr, "beaconnav-sim: out of memory for the event queue\n");
      exit(1);
    }
    clock->heap = heap;
    clock->capacity = capacity;
  }
  if (when < clock->now) {
    ++clock->late_events;
    when = clock->now;
  }
  sim_event_t* event = &clock->heap[clock->count];
  memset(event, 0, sizeof *event);
  event->when = when;
  event->order = clock->next_order++;
  event->fire = fire;
  event->target = target;
  event->arg = arg;
  if (data != NULL && len > sizeof event->data) {
    fprintf(stderr, "beaconnav-sim: event data of %zu bytes does not fit\n", len);
    exit(1);
  }
  if (data != NULL && len > 0) memcpy(event->data, data, len);
  sift_up(clock, clock->count++);
}

void sim_cancel(sim_clock_t* clock, sim_event_fn fire, void* target) {
  size_t kept = 0;
  for (size_t i = 0; i < clock->count; ++i) {
    if (clock->heap[i].fire == fire && clock->heap[i].target == target) continue;
    clock->heap[kept++] = clock->heap[i];
  }
  clock->count = kept;
  for (size_t i = clock->count / 2 + 1; i-- > 0;) sift_down(clock, i);
}

uint64_t sim_next_event(const sim_clock_t* clock) {
  return clock->count ? clock->heap[0].when : UINT64_MAX;
}

void sim_fire_due(sim_clock_t* clock, uint64_t cycle) {
  while (clock->count && clock->heap[0].when <= cycle) {
    sim_event_t event = clock->heap[0];
    clock->heap[0] = clock->heap[--clock->count];
    sift_down(clock, 0);
    event.fire(&event);
  }
}

static uint64_t splitmix64(uint64_t* state) {
  uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

void sim_rng_seed(sim_rng_t* rng, uint64_t seed) {
  for (int i = 0; i < 4; ++i) rng->s[i] = splitmix64(&seed);
}

static uint64_t rotl(uint64_t x, int k) {
  return (x << k) | (x >> (64 - k));
}

static uint64_t next_u64(sim_rng_t* rng) {
  uint64_t* s = rng->s;
  const uint64_t result = rotl(s[1] * 5, 7) * 9;
  const uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl(s[3], 45);
  return result;
}

double sim_rng_uniform(sim_rng_t* rng) {
  return (double)(next_u64(rng) >> 11) * (1.0 / 9007199254740992.0);
}

double sim_rng_gaussian(sim_rng_t* rng) {
  /* Box-Muller; one value per call keeps the draw order simple to reason about. */
  double u1 = sim_rng_uniform(rng);
  double u2 = sim_rng_uniform(rng);
  if (u1 < 1e-300) u1 = 1e-300;
  return sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
}
