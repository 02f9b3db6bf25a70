// UdpArm::read and write (loop/udp_arm.hpp) make no heap allocation after construction
// (docs/embedding.md, "The arm interface"): 300 samples against a socket on 127.0.0.1 that sends
// the measurements, leaves every 50th out (a missed sample: the timeout path), duplicates every
// 30th and sends a corrupted packet every 40th, all counted by malloc_counter.cpp.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "flexarm/loop/udp_arm.hpp"
#include "loopback_peer.hpp"
#include "malloc_counter.hpp"

TEST(RealTimeUdpArm, ReadAndWriteDoNotAllocate) {
  if (!FLEXARM_MALLOC_COUNTING) GTEST_SKIP() << "no malloc counting in this build";
  using namespace flexarm;
  test_support::LoopbackPeer peer;
  ASSERT_TRUE(peer.bound());
  UdpArm arm(UdpArmSettings{"127.0.0.1", peer.port(), 1e-3, 1e-3});
  peer.aim(arm.local_port());
  auto send = [&](const ArmPacketBytes& b) { (void)peer.send(b); };
  Measurement m0;
  m0.theta = 0.5;
  long measured = 0, commands = 0;
  std::uint8_t buf[128];
  {
    flexarm_test::MallocArmed armed;
    for (std::uint32_t k = 0; k < 300; ++k) {
      if (k % 40 == 7) {
        ArmPacketBytes bad = encode(measurement_packet(k, 1e-3 * k, m0));
        bad[20] ^= 4;
        send(bad);
      }
      if (k % 50 != 25) send(encode(measurement_packet(k, 1e-3 * k, m0)));
      if (k % 30 == 3) send(encode(measurement_packet(k, 1e-3 * k, m0)));
      Measurement m;
      double t = 0;
      measured += arm.read(m, t) ? 1 : 0;
      arm.write(1.0, 2.0);
      if (recv(peer.fd(), buf, sizeof buf, 0) == static_cast<ssize_t>(kArmPacketSize)) ++commands;
    }
    EXPECT_EQ(armed.total(), 0);
  }
  EXPECT_EQ(measured, 294);  // 6 left out (k = 25, 75, ..., 275)
  EXPECT_EQ(commands, 300);
  const ArmFaultCounts f = arm.faults();
  EXPECT_EQ(f.missed, 6);
  EXPECT_EQ(f.stale, 10);      // the duplicates of k = 3, 33, ..., 273
  EXPECT_EQ(f.malformed, 8);   // k = 7, 47, ..., 287
  EXPECT_EQ(f.skipped, 0);
}
