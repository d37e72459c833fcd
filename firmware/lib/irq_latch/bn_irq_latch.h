// One captured interrupt timestamp handed from a capture ISR to the main loop: the radio IRQ's
// falling edge on both boards (beacon ICP1, robot ICP4). Header-only and plain C++ so the boards'
// timer code shares it and tests/firmware/test_irq_latch checks it on the host.
//
// Every method must run with interrupts disabled (the ISR itself, or an ATOMIC_BLOCK in the main
// loop): the latch does no locking of its own, so the AVR code decides where the critical
// sections are.
#ifndef BN_IRQ_LATCH_H
#define BN_IRQ_LATCH_H

#include <stdint.h>

namespace bn {

class IrqLatch {
 public:
  // From the ISR: keeps the edge unless an older one is still unclaimed, which wins (its payload
  // is the one the radio's flags describe; the adapter counts the lost stamp). Returns whether
  // the edge was kept.
  bool offer_locked(uint32_t us, uint8_t frac_q4) {
    if (pending_) return false;
    us_ = us;
    frac_q4_ = frac_q4;
    pending_ = true;
    return true;
  }
  // From the main loop: takes the unclaimed edge, if any.
  bool take_locked(uint32_t* us, uint8_t* frac_q4) {
    if (!pending_) return false;
    *us = us_;
    *frac_q4 = frac_q4_;
    pending_ = false;
    return true;
  }
  // Drops an unclaimed edge (before a transmission, so TX_DS gets a fresh stamp).
  void discard_locked() { pending_ = false; }
  bool pending_locked() const { return pending_; }

 private:
  volatile uint32_t us_ = 0;
  volatile uint8_t frac_q4_ = 0;
  volatile bool pending_ = false;
};

}  // namespace bn

#endif  // BN_IRQ_LATCH_H
