// bn::IrqLatch (firmware/lib/irq_latch): the capture ISR's hand-over to the main loop.
#include <gtest/gtest.h>

#include "bn_irq_latch.h"

namespace {

TEST(IrqLatchTest, AnOfferedEdgeIsTakenOnceWithItsTime) {
  bn::IrqLatch latch;
  ASSERT_TRUE(latch.offer_locked(123456u, 8));
  uint32_t us = 0;
  uint8_t frac_q4 = 0;
  ASSERT_TRUE(latch.take_locked(&us, &frac_q4));
  EXPECT_EQ(us, 123456u);
  EXPECT_EQ(frac_q4, 8);
  EXPECT_FALSE(latch.take_locked(&us, &frac_q4));
  EXPECT_FALSE(latch.pending_locked());
}

TEST(IrqLatchTest, AnEdgeWhileOneIsUnclaimedIsDroppedAndTheOlderOneKept) {
  bn::IrqLatch latch;
  ASSERT_TRUE(latch.offer_locked(100u, 0));
  EXPECT_FALSE(latch.offer_locked(200u, 8));
  uint32_t us = 0;
  uint8_t frac_q4 = 0;
  ASSERT_TRUE(latch.take_locked(&us, &frac_q4));
  EXPECT_EQ(us, 100u);
  EXPECT_EQ(frac_q4, 0);
  // Once taken, the next edge is kept again.
  EXPECT_TRUE(latch.offer_locked(300u, 0));
}

TEST(IrqLatchTest, DiscardDropsTheUnclaimedEdge) {
  bn::IrqLatch latch;
  ASSERT_TRUE(latch.offer_locked(100u, 0));
  latch.discard_locked();
  EXPECT_FALSE(latch.pending_locked());
  uint32_t us = 0;
  uint8_t frac_q4 = 0;
  EXPECT_FALSE(latch.take_locked(&us, &frac_q4));
  EXPECT_TRUE(latch.offer_locked(400u, 0));
}

}  // namespace
