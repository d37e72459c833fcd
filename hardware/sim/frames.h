/* Host-link frames the simulator itself sends or reads, made by the firmware's own protocol
 * code (firmware/lib/protocol, generated from protocol/spec.yaml), so the simulator cannot
 * drift from the wire format: BEACON_CONFIG to give each simulated beacon its id, CONFIG for a
 * scene's robot schedule, and ACK frames read back from the boards. */
#ifndef BN_SIM_FRAMES_H
#define BN_SIM_FRAMES_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Encoded frames (0x00-terminated); 0 if `cap` is too small or a value is out of range. */
size_t sim_frame_beacon_config(uint16_t token, uint8_t beacon_id, int16_t latency_trim_us,
                               uint8_t* out, size_t cap);
size_t sim_frame_config(uint16_t token, uint16_t slot_us, const uint8_t beacon_ids[8], uint8_t* out,
                        size_t cap);

typedef struct sim_frame_reader sim_frame_reader_t;
sim_frame_reader_t* sim_frame_reader_new(void);
void sim_frame_reader_free(sim_frame_reader_t* reader);
/* Feeds one byte; returns 1 when it completed an ACK frame (token and result filled in). */
int sim_frame_reader_feed_ack(sim_frame_reader_t* reader, uint8_t byte, uint16_t* token,
                              uint8_t* result);

#ifdef __cplusplus
}
#endif

#endif /* BN_SIM_FRAMES_H */
