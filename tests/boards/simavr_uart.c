/* Boot smoke test harness (tests/boards/test_images_boot.py): runs an AVR ELF in simavr for a
 * given simulated time with no radio or sensors attached, writes every byte the firmware sends
 * on UART0 to a file, and optionally feeds a file's bytes into UART0 (from 0.5 s on, one byte
 * per 100 us, slower than the host link's BN_LINK_HOST_BAUD so nothing is dropped).
 *
 *   simavr_uart ELF MCU SECONDS OUT [IN]
 */
#include <stdio.h>
#include <stdlib.h>

#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>

static FILE* g_out;

static void on_uart_byte(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  (void)param;
  fputc((int)(value & 0xFFu), g_out);
}

int main(int argc, char** argv) {
  if (argc < 5) {
    fprintf(stderr, "usage: simavr_uart ELF MCU SECONDS OUT [IN]\n");
    return 2;
  }
  elf_firmware_t firmware = {0};
  if (elf_read_firmware(argv[1], &firmware) != 0) {
    fprintf(stderr, "simavr_uart: %s: not a readable ELF\n", argv[1]);
    return 1;
  }
  avr_t* avr = avr_make_mcu_by_name(argv[2]);
  if (avr == NULL) {
    fprintf(stderr, "simavr_uart: unknown MCU %s\n", argv[2]);
    return 1;
  }
  avr_init(avr);
  avr->frequency = 16000000;
  avr_load_firmware(avr, &firmware);

  unsigned char input[512];
  size_t input_len = 0;
  if (argc > 5) {
    FILE* in = fopen(argv[5], "rb");
    if (in == NULL) {
      fprintf(stderr, "simavr_uart: cannot read %s\n", argv[5]);
      return 1;
    }
    input_len = fread(input, 1, sizeof input, in);
    fclose(in);
  }
  g_out = fopen(argv[4], "wb");
  if (g_out == NULL) {
    fprintf(stderr, "simavr_uart: cannot write %s\n", argv[4]);
    return 1;
  }
  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~AVR_UART_FLAG_STDIO; /* raw bytes to our callback only */
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          on_uart_byte, NULL);
  avr_irq_t* uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);

  const avr_cycle_count_t end = (avr_cycle_count_t)(atof(argv[3]) * 16e6);
  avr_cycle_count_t next_input = 8000000; /* 0.5 s */
  size_t input_pos = 0;
  int state = cpu_Running;
  while (avr->cycle < end && state != cpu_Done && state != cpu_Crashed) {
    state = avr_run(avr);
    if (input_pos < input_len && avr->cycle >= next_input) {
      avr_raise_irq(uart_in, input[input_pos++]);
      next_input = avr->cycle + 1600; /* 100 us */
    }
  }
  fclose(g_out);
  if (state == cpu_Crashed) {
    fprintf(stderr, "simavr_uart: the firmware crashed at cycle %llu\n",
            (unsigned long long)avr->cycle);
    return 1;
  }
  return 0;
}
