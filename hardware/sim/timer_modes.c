#include "timer_modes.h"

#include <string.h>

#include <simavr/avr_timer.h>
#include <simavr/sim_io.h>

static int fill(avr_timer_t* timer, int mode, int bits) {
  if (timer->wgm_op[mode].kind != avr_timer_wgm_none) return 0;
  timer->wgm_op[mode].kind = avr_timer_wgm_fc_pwm;
  timer->wgm_op[mode].size = (uint32_t)bits;
  return 1;
}

int timer_modes_install(avr_t* avr) {
  int filled = 0;
  for (avr_io_t* io = avr->io_port; io != NULL; io = io->next) {
    if (io->kind == NULL || strcmp(io->kind, "timer") != 0) continue;
    avr_timer_t* timer = (avr_timer_t*)io;
    if (timer->r_tcnth != 0) {
      /* 16-bit timer: WGM 1, 2, 3 = phase-correct PWM, TOP 0x00FF, 0x01FF, 0x03FF. */
      filled += fill(timer, 1, 8) + fill(timer, 2, 9) + fill(timer, 3, 10);
    } else {
      /* 8-bit timer: WGM 1 = phase-correct PWM, TOP 0xFF. */
      filled += fill(timer, 1, 8);
    }
  }
  return filled;
}
