/* beaconnav-sim: the firmware in the loop. One robot image (ATmega2560 or ATmega1280) and one
 * beacon image per scene beacon (ATmega328P, each with its own EEPROM and id), the exact ELF
 * files firmware/avr.mk builds, run by simavr on one simulated clock, wired to nRF24L01+ and
 * SRF04 models and to the scene's acoustics. README.md says how to run it and what is modelled.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <stddef.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <simavr/avr_adc.h>
#include <simavr/avr_eeprom.h>
#include <simavr/avr_ioport.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_io.h>

#include "acoustics.h"
#include "bn_constants.h"
#include "frames.h"
#include "nrf24.h"
#include "scene.h"
#include "sim_clock.h"
#include "srf04.h"
#include "timer_modes.h"

/* Longest stretch any board runs ahead before the others catch up. Every effect one board has on
 * another takes longer than this (a packet: 130 us settle + air time; a burst: >= 0.3 m of
 * sound), so no board ever runs past an event that concerns it. */
#define QUANTUM_CYCLES (64 * SIM_CYCLES_PER_US)
/* UART input: one byte per 100 us, a little slower than the host link's baud rate
 * (BN_LINK_HOST_BAUD, 10 bits per byte), so nothing overruns. */
#define UART_BYTE_CYCLES (100 * SIM_CYCLES_PER_US)
#define MAX_BOARDS (1 + SCENE_MAX_BEACONS)

typedef struct board {
  char name[32];
  int is_robot;
  const scene_beacon_t* beacon; /* NULL for the robot */
  avr_t* avr;
  elf_firmware_t firmware;
  const char* mcu;
  nrf24_t radio;
  srf04_t srf04;
  int powered;
  uint64_t power_on_cycle;
  uint8_t uart_in[1024];
  size_t uart_in_len, uart_in_pos;
  uint64_t uart_next_cycle;
  sim_frame_reader_t* acks;
  uint16_t config_token;
  int config_acked;        /* -1 none asked, 0 waiting, 1 OK, 2 refused */
  unsigned long resets;    /* every reset after power-on (watchdog, ...) */
  avr_io_t reset_probe;    /* a do-nothing IO module whose reset hook counts resets */
  avr_flashaddr_t hang_pc; /* a `rjmp .-2` outside the image: where an injected hang loops */
  const char* bootloader;
  int hang_pending; /* an injected hang waits for the main loop (interrupts enabled) */
} board_t;

typedef struct {
  const char* scene_path;
  const char* robot_elf;
  const char* robot_mcu;
  const char* beacon_elf;
  double duration_s;
  const char* pty_link;
  const char* frames_out;
  const char* truth_out;
  const char* radio_log;
  const char* uart_in;
  const char* robot_bootloader;
  const char* beacon_bootloader;
  int realtime;
  int no_robot_radio;
  int quiet;
} options_t;

static scene_t g_scene;
static sim_clock_t g_clock;
static sim_rng_t g_rng_acoustic, g_rng_radio, g_rng_srf04;
static nrf24_air_t g_air;
static board_t g_boards[MAX_BOARDS];
static int g_n_boards;
static board_t* g_robot;
static FILE* g_frames;
static FILE* g_truth;
static int g_pty_master = -1;
/* Board steps that ended more than an instruction past their stop (run_board_until): the
 * events due there would fire late by the board's clock. A model bug: should stay 0. */
static unsigned long g_overshoots;
#define OVERSHOOT_LIMIT_CYCLES 16
static unsigned long g_pty_dropped;
static double g_speed_mm_per_us;

static void die(const char* format, const char* arg) {
  fprintf(stderr, "beaconnav-sim: ");
  fprintf(stderr, format, arg);
  fputc('\n', stderr);
  exit(2);
}

/* ------------------------------------------------------------------------- acoustics */

/* c(T) = c0 * sqrt(1 + T / T0), the spec's constants (protocol/spec.yaml `constants.sound`). */
static double speed_of_sound_mm_per_us(double temperature_c) {
  const double c0 = (double)BN_SOUND_SPEED_0C_MM_PER_S / 1e6;
  const double t0 = (double)BN_SOUND_ZERO_CELSIUS_cC / 100.0;
  return c0 * sqrt(1.0 + temperature_c / t0);
}

static double distance_mm(const scene_beacon_t* b, scene_pose_t pose) {
  return hypot(pose.x - b->x, pose.y - b->y) * 1000.0;
}

static void truth_line(const board_t* beacon, uint64_t burst_cycle, double arrival_s,
                       double range_mm, const char* outcome, double amplitude) {
  if (g_truth == NULL) return;
  const double t = sim_cycles_to_s(burst_cycle);
  const scene_pose_t pose = scene_robot_pose(&g_scene, arrival_s > 0 ? arrival_s : t);
  fprintf(g_truth,
          "{\"t\": %.7f, \"robot\": {\"x\": %.6f, \"y\": %.6f, \"theta_deg\": %.4f}, "
          "\"robot_clock_us\": %.1f, \"burst\": {\"beacon_id\": %d, \"range_mm\": %.3f, "
          "\"outcome\": \"%s\"",
          t, pose.x, pose.y, pose.theta_deg,
          (double)(burst_cycle - g_robot->power_on_cycle) / SIM_CYCLES_PER_US, beacon->beacon->id,
          range_mm, outcome);
  if (arrival_s > 0) fprintf(g_truth, ", \"arrival_t\": %.7f", arrival_s);
  if (isfinite(amplitude)) fprintf(g_truth, ", \"amplitude\": %.4f", amplitude);
  fprintf(g_truth, "}, \"distances_mm\": {");
  for (int i = 0; i < g_scene.n_beacons; ++i)
    fprintf(g_truth, "%s\"%d\": %.3f", i ? ", " : "", g_scene.beacons[i].id,
            distance_mm(&g_scene.beacons[i], pose));
  fprintf(g_truth, "}}\n");
}

typedef struct {
  double range_m, amplitude;
} arrival_t;

static void ev_arrival(sim_event_t* event) {
  arrival_t a;
  memcpy(&a, event->data, sizeof a);
  if (g_robot->powered) srf04_hear(&g_robot->srf04, event->when, a.range_m, a.amplitude);
}

static void schedule_arrival(uint64_t when, double range_m, double amplitude) {
  const arrival_t a = {range_m, amplitude};
  sim_schedule(&g_clock, when, ev_arrival, NULL, 0, &a, sizeof a);
}

/* The room's echo tail: echo_tail_count reflections of a burst that left at burst_cycle and
 * travelled direct_us on its direct path, each later by an exponentially distributed delay
 * (mean echo_tail_ms), with the amplitude of the on-axis direct sound times echo_tail_gain *
 * exp(-delay / echo_tail_ms) (the reverberant field decays in time). Not blocked by what
 * blocks the direct path; whichever sound crosses the threshold first while the receiver
 * listens is taken (one detection per trigger), also in a later cycle. Random numbers are
 * drawn for every reflection, whatever happens to it. */
static void schedule_echo_tail(uint64_t burst_cycle, double direct_us) {
  const scene_noise_t* n = &g_scene.noise;
  if (n->echo_tail_ms <= 0) return;
  for (int i = 0; i < n->echo_tail_count; ++i) {
    const double u = sim_rng_uniform(&g_rng_acoustic);
    const double extra_us = -n->echo_tail_ms * 1000.0 * log(1.0 - u);
    const double path_us = direct_us + extra_us;
    const double gain = n->echo_tail_gain * exp(-extra_us / (n->echo_tail_ms * 1000.0));
    schedule_arrival(burst_cycle + (uint64_t)(path_us * SIM_CYCLES_PER_US + 0.5),
                     path_us * g_speed_mm_per_us / 1000.0,
                     acoustic_amplitude(n, direct_us * g_speed_mm_per_us / 1000.0, gain));
  }
}

/* The robot's own SRF04 burst, when its transmitter was not desoldered: it echoes off the floor
 * (path 2 h) and reaches the receiver inside the capture window, weakened by the cover. */
static void on_robot_burst(void* ctx, uint64_t burst_cycle) {
  (void)ctx;
  const double path_m = 2.0 * g_scene.robot_height_m;
  const double cover_db =
      g_scene.robot_transmitter == TRANSMITTER_COVERED ? g_scene.robot_cover_db : 0.0;
  const double path_us = path_m * 1000.0 / g_speed_mm_per_us;
  schedule_arrival(burst_cycle + (uint64_t)(path_us * SIM_CYCLES_PER_US + 0.5), path_m,
                   acoustic_amplitude(&g_scene.noise, path_m, pow(10.0, -cover_db / 20.0)));
}

/* A beacon's SRF04 sends its burst at burst_cycle: when and whether it reaches the robot's
 * receiver, from the scene alone (positions, blocked/NLOS intervals, noise). */
static void on_beacon_burst(void* ctx, uint64_t burst_cycle) {
  board_t* beacon = ctx;
  const scene_beacon_t* b = beacon->beacon;
  const double t = sim_cycles_to_s(burst_cycle);
  /* The robot moves while the sound flies: solve |p(t + tof) - b| = c tof by iteration. */
  double tof_us = distance_mm(b, scene_robot_pose(&g_scene, t)) / g_speed_mm_per_us;
  for (int i = 0; i < 3; ++i)
    tof_us = distance_mm(b, scene_robot_pose(&g_scene, t + tof_us * 1e-6)) / g_speed_mm_per_us;
  const double range_mm = tof_us * g_speed_mm_per_us;
  const double arrival_s = t + tof_us * 1e-6;
  /* Draw every random number for this burst, in a fixed order, whatever happens to it. */
  const double jitter = sim_rng_gaussian(&g_rng_acoustic);
  const double drop = sim_rng_uniform(&g_rng_acoustic);
  schedule_echo_tail(burst_cycle, tof_us);
  const scene_pose_t at = scene_robot_pose(&g_scene, arrival_s);
  const double off_axis_deg = acoustic_off_axis_deg(b->x, b->y, b->theta_deg, at.x, at.y);
  const double amplitude = acoustic_amplitude(&g_scene.noise, range_mm / 1000.0,
                                              acoustic_beam_gain(&g_scene.noise, off_axis_deg));
  if (scene_in_intervals(b->blocked, b->n_blocked, arrival_s)) {
    truth_line(beacon, burst_cycle, arrival_s, range_mm, "blocked", amplitude);
    return;
  }
  if (drop < g_scene.noise.dropout) {
    truth_line(beacon, burst_cycle, arrival_s, range_mm, "dropped", amplitude);
    return;
  }
  double delay_us = tof_us + g_scene.noise.jitter_us * jitter;
  const int nlos = scene_in_intervals(b->nlos, b->n_nlos, arrival_s);
  if (nlos) delay_us += g_scene.noise.nlos_extra_us;
  if (delay_us < 0) delay_us = 0;
  const uint64_t arrival = burst_cycle + (uint64_t)(delay_us * SIM_CYCLES_PER_US + 0.5);
  schedule_arrival(arrival, range_mm / 1000.0, amplitude);
  const int weak = srf04_threshold_delay_us(&g_robot->srf04, amplitude) < 0;
  truth_line(beacon, burst_cycle, sim_cycles_to_s(arrival), range_mm,
             weak   ? "weak"
             : nlos ? "nlos"
                    : "direct",
             amplitude);
}

/* ------------------------------------------------------------------------- boards */

static void no_sleep(avr_t* avr, avr_cycle_count_t how_long) {
  (void)avr;
  (void)how_long; /* flat out: the main loop paces --realtime runs itself */
}

/* run_board_until's stop at its target cycle. simavr runs the cycle timers after each
 * instruction and then, if the core sleeps, jumps it to the next timer still queued. When the
 * instruction just before the target is SLEEP, this timer fires in that same step and the jump
 * went on to the core's next timer of its own (up to ~1 ms later, a Timer 0 tick): the board
 * overshot the target, and the events due at the target (a radio's TX_DS) fired that late,
 * stamped by the board's overshot clock (a PING's TX_DS 944 us late made a range 322 mm
 * short). A sleeping core is stopped one cycle later instead: one more turn of this timer. */
static avr_cycle_count_t stop_here(avr_t* avr, avr_cycle_count_t when, void* param) {
  (void)param;
  return avr->state == cpu_Sleeping ? when + 1 : 0;
}

static void on_robot_uart(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  (void)param;
  const uint8_t byte = (uint8_t)value;
  if (g_frames != NULL) fputc(byte, g_frames);
  if (g_pty_master >= 0 && write(g_pty_master, &byte, 1) != 1) ++g_pty_dropped;
}

static void on_beacon_uart(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  board_t* board = param;
  uint16_t token = 0;
  uint8_t result = 0;
  if (board->acks && sim_frame_reader_feed_ack(board->acks, (uint8_t)value, &token, &result) &&
      token == board->config_token) {
    board->config_acked = result == 0 ? 1 : 2;
  }
}

static void queue_uart(board_t* board, const uint8_t* bytes, size_t len, uint64_t from_cycle) {
  if (board->uart_in_pos == board->uart_in_len) {
    board->uart_in_pos = board->uart_in_len = 0;
    if (board->uart_next_cycle < from_cycle) board->uart_next_cycle = from_cycle;
  }
  if (len > sizeof board->uart_in - board->uart_in_len)
    len = sizeof board->uart_in - board->uart_in_len;
  memcpy(board->uart_in + board->uart_in_len, bytes, len);
  board->uart_in_len += len;
}

static void count_reset(struct avr_io_t* io) {
  board_t* board = (board_t*)((char*)io - offsetof(board_t, reset_probe));
  ++board->resets;
}

static int hex_byte(const char* text, unsigned* out) {
  unsigned value = 0;
  for (int i = 0; i < 2; ++i) {
    const char c = text[i];
    value <<= 4;
    if (c >= '0' && c <= '9')
      value |= (unsigned)(c - '0');
    else if (c >= 'A' && c <= 'F')
      value |= (unsigned)(c - 'A' + 10);
    else if (c >= 'a' && c <= 'f')
      value |= (unsigned)(c - 'a' + 10);
    else
      return -1;
  }
  *out = value;
  return 0;
}

/* The bootloader image at its own address (an Intel HEX file, e.g. the Arduino core's
 * optiboot_atmega328.hex); the chip starts there, as with the BOOTRST fuse programmed. Read
 * here rather than with simavr 1.6's read_ihex_chunks, which refuses the start-address records
 * (type 03) Optiboot's file has. */
static void load_bootloader(board_t* board, const char* path) {
  FILE* file = fopen(path, "r");
  if (file == NULL) die("%s: cannot read", path);
  char line[600];
  uint32_t base = 0, lowest = UINT32_MAX;
  int line_no = 0, ended = 0;
  while (!ended && fgets(line, sizeof line, file) != NULL) {
    ++line_no;
    if (line[0] != ':') continue;
    unsigned count = 0, hi = 0, lo = 0, type = 0, sum = 0, byte = 0;
    if (hex_byte(line + 1, &count) || hex_byte(line + 3, &hi) || hex_byte(line + 5, &lo) ||
        hex_byte(line + 7, &type) || strlen(line) < 11 + 2 * count)
      die("%s: not an Intel HEX line", path);
    sum = count + hi + lo + type;
    uint8_t data[256];
    for (unsigned i = 0; i <= count; ++i) {
      if (hex_byte(line + 9 + 2 * i, &byte)) die("%s: not an Intel HEX line", path);
      if (i < count) data[i] = (uint8_t)byte;
      sum += byte;
    }
    if ((sum & 0xFF) != 0) die("%s: Intel HEX checksum error", path);
    const uint32_t address = base + (hi << 8 | lo);
    if (type == 0) {
      if (address < board->firmware.flashsize) die("%s: overlaps the application image", path);
      if (address + count > (uint32_t)board->avr->flashend + 1)
        die("%s: does not fit this chip's flash", path);
      memcpy(board->avr->flash + address, data, count);
      if (address < lowest) lowest = address;
    } else if (type == 1) {
      ended = 1;
    } else if (type == 2 && count == 2) {
      base = (uint32_t)(data[0] << 8 | data[1]) << 4;
    } else if (type == 4 && count == 2) {
      base = (uint32_t)(data[0] << 8 | data[1]) << 16;
    } /* 03, 05: start addresses, meaningless for an AVR */
  }
  fclose(file);
  if (lowest == UINT32_MAX) die("%s: no data records", path);
  board->avr->reset_pc = lowest;
  board->avr->pc = lowest;
  board->bootloader = path;
}

/* Each beacon gets its id (and trim) the way an installer sets it: BEACON_CONFIG over its
 * serial port, 30 ms after power-on (EEPROM keeps it across resets). */
static void queue_beacon_config(board_t* board) {
  const scene_beacon_t* b = board->beacon;
  uint8_t frame[64];
  const size_t len = sim_frame_beacon_config(board->config_token, (uint8_t)b->id,
                                             (int16_t)b->latency_trim_us, frame, sizeof frame);
  if (len == 0) die("%s: cannot encode BEACON_CONFIG", board->name);
  board->uart_in_pos = board->uart_in_len = 0;
  board->uart_next_cycle = 0;
  /* Behind a bootloader, after its upload wait (about a second for ATmegaBOOT). */
  const double delay_s = board->bootloader != NULL ? 2.0 : 0.03;
  queue_uart(board, frame, len, g_clock.now + sim_s_to_cycles(delay_s));
  board->config_acked = 0;
}

static void make_board(board_t* board, const char* elf, const char* mcu) {
  /* simavr prints "Loaded ..." lines on stdout while it loads; stdout stays ours. */
  fflush(stdout);
  const int saved_stdout = dup(STDOUT_FILENO);
  const int null_fd = open("/dev/null", O_WRONLY);
  if (null_fd >= 0) dup2(null_fd, STDOUT_FILENO);
  const int read_status = elf_read_firmware(elf, &board->firmware);
  fflush(stdout);
  if (saved_stdout >= 0) dup2(saved_stdout, STDOUT_FILENO);
  if (null_fd >= 0) close(null_fd);
  if (saved_stdout >= 0) close(saved_stdout);
  if (read_status != 0) die("%s: not a readable AVR ELF", elf);
  board->avr = avr_make_mcu_by_name(mcu);
  if (board->avr == NULL) die("unknown MCU %s", mcu);
  board->mcu = mcu;
  avr_init(board->avr);
  board->avr->frequency = 16000000;
  timer_modes_install(board->avr);
  fflush(stdout);
  const int saved = dup(STDOUT_FILENO);
  const int devnull = open("/dev/null", O_WRONLY);
  if (devnull >= 0) dup2(devnull, STDOUT_FILENO);
  avr_load_firmware(board->avr, &board->firmware);
  fflush(stdout);
  if (saved >= 0) dup2(saved, STDOUT_FILENO);
  if (devnull >= 0) close(devnull);
  if (saved >= 0) close(saved);
  board->avr->sleep = no_sleep;
  board->reset_probe.kind = "reset-probe";
  board->reset_probe.reset = count_reset;
  avr_register_io(board->avr, &board->reset_probe);
  /* An injected hang jumps here: `rjmp .-2` (0xCFFF) just after the image, never executed
   * otherwise (interrupts still run; only the main loop is stuck, as with a real hang). */
  board->hang_pc = (board->firmware.flashsize + 1u) & ~1u;
  board->avr->flash[board->hang_pc] = 0xFF;
  board->avr->flash[board->hang_pc + 1] = 0xCF;
  board->avr->log = 0;
  uint32_t flags = 0;
  avr_ioctl(board->avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
  avr_ioctl(board->avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  board->config_acked = -1;
}

static void set_analog(board_t* robot) {
  if (robot->beacon != NULL) {
    /* hardware/beacon/pins.h: RAW through a 20k/10k divider on A0 (PC0), read against AVCC
     * (simavr would otherwise take 3.3 V), measured against the 1.1 V bandgap. */
    const scene_beacon_t* b = robot->beacon;
    robot->avr->avcc = (uint32_t)(b->avcc_v * 1000.0 + 0.5);
    robot->avr->vcc = robot->avr->avcc;
    avr_raise_irq(avr_io_getirq(robot->avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0),
                  (uint32_t)(b->supply_v * 1000.0 / 3.0 + 0.5));
    return;
  }
  /* hardware/robot/pins.h: TMP36 on A0 (PF0), 10 mV per degree C, 500 mV at 0 C; AVCC is the
   * ADC reference, the 1.1 V bandgap is simavr's (exactly 1100 mV). */
  robot->avr->avcc = (uint32_t)(g_scene.avcc_v * 1000.0 + 0.5);
  robot->avr->vcc = robot->avr->avcc;
  const double tmp36_mV = 500.0 + 10.0 * g_scene.temperature_c;
  avr_raise_irq(avr_io_getirq(robot->avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0),
                (uint32_t)(tmp36_mV < 0 ? 0 : tmp36_mV + 0.5));
}

static void power(board_t* board, int on) {
  if (on == board->powered) return;
  board->powered = on;
  board->radio.powered = on;
  srf04_set_powered(&board->srf04, on);
  if (!on && board->config_acked == 0) board->config_acked = -1; /* off before it was set */
  if (on) {
    avr_reset(board->avr);
    board->avr->cycle = g_clock.now;
    board->power_on_cycle = g_clock.now;
    nrf24_power_on(&board->radio);
    set_analog(board);
    if (board->beacon != NULL && board->config_acked != 1) queue_beacon_config(board);
  }
}

static void setup_robot(board_t* robot, const options_t* opt) {
  snprintf(robot->name, sizeof robot->name, "robot");
  robot->is_robot = 1;
  make_board(robot, opt->robot_elf, opt->robot_mcu);
  if (opt->robot_bootloader != NULL) load_bootloader(robot, opt->robot_bootloader);
  /* hardware/robot/pins.h: CSN D53 = PB0, CE D40 = PG1, IRQ D49 = PL0 (ICP4); SRF04 TRIG D47 =
   * PL2, ECHO D48 = PL1 (ICP5). */
  nrf24_attach(&robot->radio, &g_air, &g_clock, robot->avr, robot->name, 'B', 0, 'G', 1, 'L', 0);
  robot->radio.present = !opt->no_robot_radio;
  robot->radio.clone = g_scene.clone_radios;
  robot->srf04.timeout_us = g_scene.echo_timeout_us;
  robot->srf04.threshold_us_per_m = g_scene.noise.threshold_us_per_m;
  robot->srf04.trigger_delay_us = g_scene.noise.trigger_delay_us;
  robot->srf04.trigger_jitter_us = g_scene.noise.trigger_jitter_us;
  robot->srf04.ring_up_us = g_scene.noise.ring_up_us;
  if (g_scene.robot_transmitter != TRANSMITTER_REMOVED) robot->srf04.on_burst = on_robot_burst;
  srf04_attach(&robot->srf04, &g_clock, robot->avr, &g_rng_srf04, robot->name, 'L', 2, 'L', 1);
  avr_irq_register_notify(avr_io_getirq(robot->avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          on_robot_uart, robot);
  set_analog(robot);
}

static void setup_beacon(board_t* board, const scene_beacon_t* b, const options_t* opt) {
  snprintf(board->name, sizeof board->name, "beacon %d", b->id);
  board->beacon = b;
  make_board(board, opt->beacon_elf, "atmega328p");
  if (opt->beacon_bootloader != NULL) load_bootloader(board, opt->beacon_bootloader);
  /* hardware/beacon/pins.h: CSN D2 = PD2, CE D7 = PD7, IRQ D8 = PB0 (ICP1), TRIG D9 = PB1 (OC1A);
   * ECHO is not wired. */
  nrf24_attach(&board->radio, &g_air, &g_clock, board->avr, board->name, 'D', 2, 'D', 7, 'B', 0);
  board->radio.clone = g_scene.clone_radios;
  board->srf04.timeout_us = g_scene.echo_timeout_us;
  board->srf04.trigger_delay_us = g_scene.noise.trigger_delay_us;
  board->srf04.trigger_jitter_us = g_scene.noise.trigger_jitter_us;
  board->srf04.on_burst = on_beacon_burst;
  board->srf04.ctx = board;
  srf04_attach(&board->srf04, &g_clock, board->avr, &g_rng_srf04, board->name, 'B', 1, 0, 0);
  avr_irq_register_notify(avr_io_getirq(board->avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          on_beacon_uart, board);
  set_analog(board);
  board->acks = sim_frame_reader_new();
  board->config_token = (uint16_t)(0x5100 + b->id);
  queue_beacon_config(board);
}

static void run_board_until(board_t* board, uint64_t target) {
  avr_t* avr = board->avr;
  if (!board->powered) return;
  /* A sleeping core jumps to its next cycle timer: make `target` one. */
  avr_cycle_timer_register(avr, target > avr->cycle ? target - avr->cycle : 1, stop_here, NULL);
  while (avr->cycle < target) {
    const int state = avr->state;
    if (state == cpu_Done || state == cpu_Crashed) {
      fprintf(stderr, "beaconnav-sim: %s stopped (%s) at t = %.6f s\n", board->name,
              state == cpu_Crashed ? "crashed" : "sleeping with interrupts off",
              sim_cycles_to_s(avr->cycle));
      board->powered = 0;
      return;
    }
    avr_run(avr);
  }
  if (avr->cycle > target + OVERSHOOT_LIMIT_CYCLES) ++g_overshoots;
}

/* The injected hang: the main loop gets stuck (interrupts keep running), as when a driver call
 * never returns. Only taken in the main loop (SREG.I set), not inside an ISR or an atomic
 * block: a hang with interrupts off is another fault (the watchdog's interrupt-then-reset
 * mode, which the boards use, never gets to the reset then, on the real chip too). */
static void maybe_hang(board_t* board) {
  if (!board->hang_pending || !board->powered || !board->avr->sreg[S_I]) return;
  board->avr->pc = board->hang_pc;
  board->hang_pending = 0;
}

static void feed_uart(board_t* board) {
  if (!board->powered || board->uart_in_pos >= board->uart_in_len) return;
  if (g_clock.now < board->uart_next_cycle) return;
  avr_raise_irq(avr_io_getirq(board->avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT),
                board->uart_in[board->uart_in_pos++]);
  board->uart_next_cycle = g_clock.now + UART_BYTE_CYCLES;
}

/* ------------------------------------------------------------------------- pty link */

static char g_pty_slave[256];

/* Opened once a host has had the port open (or at once, flat out) and kept open, never read, so
 * the master sees no hang-up between host sessions. */
static void keep_pty_open(void) {
  if (open(g_pty_slave, O_RDWR | O_NOCTTY) < 0) die("cannot open the pty: %s", strerror(errno));
}

static void open_pty(const char* link, int wait_for_host) {
  g_pty_master = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (g_pty_master < 0 || grantpt(g_pty_master) != 0 || unlockpt(g_pty_master) != 0)
    die("cannot open a pty: %s", strerror(errno));
  const char* slave = ptsname(g_pty_master);
  if (slave == NULL || strlen(slave) >= sizeof g_pty_slave) die("%s", "no usable pty name");
  strcpy(g_pty_slave, slave);
  /* Raw bytes both ways, as a USB serial port is once the host has opened it. */
  int slave_fd = open(slave, O_RDWR | O_NOCTTY);
  if (slave_fd >= 0) {
    struct termios tio;
    if (tcgetattr(slave_fd, &tio) == 0) {
      cfmakeraw(&tio);
      tcsetattr(slave_fd, TCSANOW, &tio);
    }
    /* Flat out: kept open at once. Waiting for the host: closed, so the master hangs up
     * until the host opens its side. */
    if (wait_for_host) close(slave_fd);
  }
  unlink(link);
  if (symlink(slave, link) != 0) die("cannot create the --pty-link symlink: %s", strerror(errno));
  if (!isatty(g_pty_master)) die("%s", "pty master is not a tty");
}

/* --realtime with --pty-link: simulated time starts once a host has opened the pty, as a real
 * board's time starts when the host opening its port resets it (the Mega's DTR auto-reset), so
 * however long the host takes to start, it misses nothing the scene times. Until then no slave
 * side is open and the master polls as hung up. */
static void wait_for_pty_host(const char* link, int quiet) {
  if (!quiet) fprintf(stderr, "beaconnav-sim: waiting for a host to open %s\n", link);
  for (;;) {
    struct pollfd p = {g_pty_master, POLLIN, 0};
    if (poll(&p, 1, 0) >= 0 && (p.revents & POLLHUP) == 0) break;
    struct timespec ts = {0, 5000000L};
    nanosleep(&ts, NULL);
  }
  keep_pty_open();
}

static void poll_pty(void) {
  if (g_pty_master < 0 || g_robot == NULL) return;
  uint8_t buffer[256];
  const size_t room = sizeof g_robot->uart_in - (g_robot->uart_in_len - g_robot->uart_in_pos);
  if (room < sizeof buffer) return;
  const ssize_t n = read(g_pty_master, buffer, sizeof buffer);
  if (n > 0) queue_uart(g_robot, buffer, (size_t)n, g_clock.now);
}

/* ------------------------------------------------------------------------- main */

static void usage(void) {
  fprintf(stderr,
          "usage: beaconnav-sim --scene FILE [--duration-s S] [--frames-out FILE]\n"
          "                     [--truth-out FILE] [--pty-link PATH] [--realtime]\n"
          "                     [--robot-elf ELF] [--robot-mcu atmega2560|atmega1280]\n"
          "                     [--beacon-elf ELF] [--radio-log FILE] [--uart-in FILE]\n"
          "                     [--robot-bootloader HEX] [--beacon-bootloader HEX]\n"
          "                     [--no-robot-radio] [--quiet]\n");
  exit(2);
}

static void parse_options(int argc, char** argv, options_t* opt) {
  memset(opt, 0, sizeof *opt);
  opt->robot_elf = "build/avr/robot/robot.elf";
  opt->robot_mcu = "atmega2560";
  opt->beacon_elf = "build/avr/beacon/beacon.elf";
  opt->duration_s = 5.0;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const char* value = i + 1 < argc ? argv[i + 1] : NULL;
#define TAKE(name, field)       \
  if (strcmp(a, name) == 0) {   \
    if (value == NULL) usage(); \
    opt->field = value;         \
    ++i;                        \
    continue;                   \
  }
    TAKE("--scene", scene_path)
    TAKE("--robot-elf", robot_elf)
    TAKE("--robot-mcu", robot_mcu)
    TAKE("--beacon-elf", beacon_elf)
    TAKE("--pty-link", pty_link)
    TAKE("--frames-out", frames_out)
    TAKE("--truth-out", truth_out)
    TAKE("--radio-log", radio_log)
    TAKE("--uart-in", uart_in)
    TAKE("--robot-bootloader", robot_bootloader)
    TAKE("--beacon-bootloader", beacon_bootloader)
#undef TAKE
    if (strcmp(a, "--duration-s") == 0 && value != NULL) {
      char* end = NULL;
      opt->duration_s = strtod(value, &end);
      if (end == value || *end != '\0' || !(opt->duration_s > 0) || opt->duration_s > 1e6)
        die("--duration-s: expected seconds > 0, not '%s'", value);
      ++i;
    } else if (strcmp(a, "--realtime") == 0) {
      opt->realtime = 1;
    } else if (strcmp(a, "--no-robot-radio") == 0) {
      opt->no_robot_radio = 1;
    } else if (strcmp(a, "--quiet") == 0) {
      opt->quiet = 1;
    } else {
      usage();
    }
  }
  if (opt->scene_path == NULL) usage();
}

static FILE* open_out(const char* path, const char* mode) {
  if (path == NULL) return NULL;
  FILE* f = fopen(path, mode);
  if (f == NULL) die("cannot write %s", path);
  return f;
}

static void apply_scene_events(uint64_t from, uint64_t to) {
  for (int i = 0; i < g_scene.n_events; ++i) {
    const scene_event_t* e = &g_scene.events[i];
    const uint64_t at = sim_s_to_cycles(e->t);
    if (at < from || at >= to) continue;
    board_t* target = NULL;
    for (int k = 0; k < g_n_boards; ++k) {
      board_t* b = &g_boards[k];
      if ((e->beacon_id == 0 && b->is_robot) || (b->beacon && b->beacon->id == e->beacon_id))
        target = b;
    }
    if (target == NULL) {
      fprintf(stderr, "beaconnav-sim: %s: events[%d]: no beacon %d in the scene\n", g_scene.path, i,
              e->beacon_id);
      exit(2);
    }
    if (e->kind == EVENT_OFF) power(target, 0);
    if (e->kind == EVENT_ON) power(target, 1);
    if (e->kind == EVENT_HANG && target->powered) target->hang_pending = 1;
  }
}

static double wall_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

int main(int argc, char** argv) {
  options_t opt;
  parse_options(argc, argv, &opt);
  if (scene_load(opt.scene_path, &g_scene) != 0) return 2;
  if (g_scene.n_walls > 0 && !opt.quiet) {
    int precomputed = 0;
    for (int i = 0; i < g_scene.n_beacons; ++i)
      precomputed = precomputed || g_scene.beacons[i].n_blocked || g_scene.beacons[i].n_nlos;
    if (!precomputed)
      fprintf(stderr,
              "beaconnav-sim: %s: walls are not evaluated here; line of sight comes from the "
              "beacons' blocked/nlos intervals (beaconnav simulate --scene-out writes them)\n",
              g_scene.path);
  }
  g_speed_mm_per_us = speed_of_sound_mm_per_us(g_scene.temperature_c);
  sim_clock_init(&g_clock);
  sim_rng_seed(&g_rng_acoustic, g_scene.seed * 3 + 1);
  sim_rng_seed(&g_rng_radio, g_scene.seed * 3 + 2);
  sim_rng_seed(&g_rng_srf04, g_scene.seed * 3 + 3);
  g_air.loss = g_scene.noise.radio_loss;
  g_air.rng = &g_rng_radio;
  g_frames = open_out(opt.frames_out, "wb");
  g_truth = open_out(opt.truth_out, "w");
  /* --realtime: every truth line reaches the file at once. Flushing only while waiting for the
   * wall clock left a loaded host (the simulator behind the wall clock, never waiting) up to a
   * buffer's worth (~1.3 simulated s) behind what a follower of the file saw (truth_time_s). */
  if (g_truth != NULL && opt.realtime) setvbuf(g_truth, NULL, _IOLBF, 0);
  FILE* radio_log = open_out(opt.radio_log, "w");

  g_robot = &g_boards[g_n_boards++];
  setup_robot(g_robot, &opt);
  g_robot->radio.log = radio_log;
  for (int i = 0; i < g_scene.n_beacons; ++i) {
    setup_beacon(&g_boards[g_n_boards], &g_scene.beacons[i], &opt);
    g_boards[g_n_boards++].radio.log = radio_log;
  }
  for (int i = 1; i < g_n_boards; ++i) g_boards[i].powered = 1;

  const uint64_t robot_on = sim_s_to_cycles(g_scene.robot_on_s);
  const double robot_boot_s = opt.robot_bootloader != NULL ? 2.0 : 0.0;
  int any_schedule = 0;
  uint8_t schedule[8] = {0};
  for (int i = 0; i < 8; ++i) {
    schedule[i] = (uint8_t)g_scene.robot_schedule[i];
    any_schedule = any_schedule || schedule[i];
  }
  if (any_schedule) {
    uint8_t frame[64];
    const size_t len =
        sim_frame_config(0x5200, (uint16_t)g_scene.robot_slot_us, schedule, frame, sizeof frame);
    if (len == 0) die("%s: robot.schedule cannot be encoded as CONFIG", g_scene.path);
    /* After the robot's setup() (its Serial is up within milliseconds of power-on). Behind a
     * bootloader, after its upload wait, as a host does after opening the port: the Mega's
     * stk500v2 takes any byte in its first second for an upload and then ignores the line until
     * it has been silent for seconds, so a CONFIG sent at once is lost (README). */
    queue_uart(g_robot, frame, len, robot_on + sim_s_to_cycles(robot_boot_s + 0.05));
  }
  if (opt.uart_in != NULL) {
    FILE* in = fopen(opt.uart_in, "rb");
    if (in == NULL) die("cannot read %s", opt.uart_in);
    uint8_t bytes[1024];
    const size_t len = fread(bytes, 1, sizeof bytes, in);
    fclose(in);
    queue_uart(g_robot, bytes, len, robot_on + sim_s_to_cycles(robot_boot_s + 0.5));
  }
  if (opt.pty_link != NULL) {
    open_pty(opt.pty_link, opt.realtime);
    if (opt.realtime) wait_for_pty_host(opt.pty_link, opt.quiet);
  }

  uint64_t end = sim_s_to_cycles(opt.duration_s);
  /* With --radio-log, run on (at most 0.1 s) until the robot's radio listens again, so the
   * register dump shows the state between pings rather than whatever a ping left mid-way. */
  const uint64_t run_on_end = end + sim_s_to_cycles(0.1);
  const double wall_start = wall_s();
  uint64_t last_events = 0;
  for (;;) {
    if (g_clock.now >= end) {
      const int listening = (g_robot->radio.reg[0][0] & 0x01) != 0;
      if (radio_log == NULL || listening || end >= run_on_end) break;
      end += QUANTUM_CYCLES;
    }
    if (!g_robot->powered && g_clock.now >= robot_on && g_robot->power_on_cycle == 0) {
      g_robot->avr->cycle = g_clock.now;
      g_robot->power_on_cycle = g_clock.now ? g_clock.now : 1;
      g_robot->powered = 1;
    }
    uint64_t target = g_clock.now + QUANTUM_CYCLES;
    const uint64_t next = sim_next_event(&g_clock);
    if (next < target) target = next;
    if (g_robot->power_on_cycle == 0 && robot_on > g_clock.now && robot_on < target)
      target = robot_on;
    if (target > end) target = end;
    if (target <= g_clock.now) target = g_clock.now + 1;
    for (int i = 0; i < g_n_boards; ++i) run_board_until(&g_boards[i], target);
    g_clock.now = target;
    apply_scene_events(last_events, target);
    last_events = target;
    sim_fire_due(&g_clock, target);
    for (int i = 0; i < g_n_boards; ++i) {
      feed_uart(&g_boards[i]);
      maybe_hang(&g_boards[i]);
    }
    poll_pty();
    if (opt.realtime) {
      const double ahead = sim_cycles_to_s(g_clock.now) - (wall_s() - wall_start);
      if (ahead > 0.002) {
        /* While it waits for the wall clock, what it wrote so far reaches the files: a test
         * (or a person) can follow --truth-out and --frames-out as the run goes on. */
        if (g_truth != NULL) fflush(g_truth);
        if (g_frames != NULL) fflush(g_frames);
        struct timespec ts = {0, (long)(ahead * 1e9)};
        nanosleep(&ts, NULL);
      }
    }
  }
  const double wall = wall_s() - wall_start;

  if (radio_log != NULL) {
    nrf24_dump_registers(&g_robot->radio, radio_log);
    fclose(radio_log);
  }
  if (g_frames != NULL) fclose(g_frames);
  if (g_truth != NULL) fclose(g_truth);
  int status = 0;
  for (int i = 1; i < g_n_boards; ++i) {
    if (g_boards[i].config_acked != 1) {
      fprintf(stderr, "beaconnav-sim: %s: BEACON_CONFIG %s\n", g_boards[i].name,
              g_boards[i].config_acked == 2 ? "refused" : "not acknowledged");
      status = 1;
    }
  }
  if (g_overshoots) {
    fprintf(stderr, "beaconnav-sim: %lu board steps ran past their stop (a model bug)\n",
            g_overshoots);
    status = 1;
  }
  if (g_clock.late_events) {
    fprintf(stderr, "beaconnav-sim: %lu events queued in the past (a model bug)\n",
            g_clock.late_events);
    status = 1;
  }
  if (!opt.quiet) {
    fprintf(stderr, "beaconnav-sim: %.3f simulated s in %.3f wall s (%.2fx), %d boards\n",
            opt.duration_s, wall, wall > 0 ? opt.duration_s / wall : 0.0, g_n_boards);
    for (int i = 0; i < g_n_boards; ++i) {
      const board_t* b = &g_boards[i];
      fprintf(stderr,
              "  %-10s radio tx %lu rx %lu lost %lu width-mismatch %lu refused-channel %lu | "
              "srf04 triggers %lu ignored %lu short %lu heard %lu timeouts %lu weak %lu | "
              "resets %lu\n",
              b->name, b->radio.tx_packets, b->radio.rx_packets, b->radio.rx_lost,
              b->radio.rx_crc_mismatch, b->radio.refused_channel, b->srf04.triggers,
              b->srf04.ignored_triggers, b->srf04.short_triggers, b->srf04.detections,
              b->srf04.timeouts, b->srf04.weak, b->resets);
    }
  }
  return status;
}
