/* simavr harness: run an ELF, drive input pins at given cycles, log output pin changes and UART.
 *   simavr_pins ELF MCU SECONDS UART_OUT PIN_LOG [drive C:PORT:PIN:LEVEL]... [watch PORT:PIN]...
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/avr_ioport.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>

typedef struct {
  unsigned long long cycle;
  char port;
  int pin;
  int level;
} drive_t;

static FILE* g_uart;
static FILE* g_pins;
static avr_t* g_avr;

static void on_uart(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  (void)param;
  fputc((int)(value & 0xFFu), g_uart);
}

static void on_pin(struct avr_irq_t* irq, uint32_t value, void* param) {
  const char* name = (const char*)param;
  (void)irq;
  fprintf(g_pins, "%s %u %llu\n", name, value, (unsigned long long)g_avr->cycle);
}

int main(int argc, char** argv) {
  if (argc < 6) {
    fprintf(stderr, "usage: simavr_pins ELF MCU SECONDS UART_OUT PIN_LOG [drive|watch ...]\n");
    return 2;
  }
  elf_firmware_t firmware = {0};
  if (elf_read_firmware(argv[1], &firmware) != 0) return 1;
  g_avr = avr_make_mcu_by_name(argv[2]);
  if (g_avr == NULL) return 1;
  avr_init(g_avr);
  g_avr->frequency = 16000000;
  avr_load_firmware(g_avr, &firmware);
  g_uart = fopen(argv[4], "wb");
  g_pins = fopen(argv[5], "w");
  uint32_t flags = 0;
  avr_ioctl(g_avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~AVR_UART_FLAG_STDIO;
  avr_ioctl(g_avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          on_uart, NULL);
  drive_t drives[64];
  int n_drives = 0;
  for (int i = 6; i + 1 < argc; i += 2) {
    if (strcmp(argv[i], "drive") == 0 && n_drives < 64) {
      drive_t* d = &drives[n_drives++];
      if (sscanf(argv[i + 1], "%llu:%c:%d:%d", &d->cycle, &d->port, &d->pin, &d->level) != 4)
        return 2;
    } else if (strcmp(argv[i], "watch") == 0) {
      char port = argv[i + 1][0];
      int pin = atoi(argv[i + 1] + 2);
      avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_IOPORT_GETIRQ(port), pin), on_pin,
                              argv[i + 1]);
    } else {
      return 2;
    }
  }
  const avr_cycle_count_t end = (avr_cycle_count_t)(atof(argv[3]) * 16e6);
  int state = cpu_Running;
  int next = 0;
  while (g_avr->cycle < end && state != cpu_Done && state != cpu_Crashed) {
    state = avr_run(g_avr);
    while (next < n_drives && g_avr->cycle >= drives[next].cycle) {
      avr_raise_irq(
          avr_io_getirq(g_avr, AVR_IOCTL_IOPORT_GETIRQ(drives[next].port), drives[next].pin),
          (uint32_t)drives[next].level);
      fprintf(g_pins, "drive %c:%d %d %llu\n", drives[next].port, drives[next].pin,
              drives[next].level, (unsigned long long)g_avr->cycle);
      ++next;
    }
  }
  fclose(g_uart);
  fclose(g_pins);
  return state == cpu_Crashed ? 1 : 0;
}
