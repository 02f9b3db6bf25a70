// UdpArm (loop/udp_arm.hpp) against a fake arm in the test: a socket on 127.0.0.1 that sends
// measurement packets in order, drops, duplicates, reorders, delays and corrupts them. Every
// sample without its measurement gets the real-time path's safe command (ControllerFault
// NonFiniteInput, the observer rejecting the sample) and a fault of the right kind; the command
// still goes out with the sample's sequence number. All packets stay on 127.0.0.1, a few dozen in all.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <utility>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/arm_loop.hpp"
#include "flexarm/loop/udp_arm.hpp"
#include "loopback_peer.hpp"

using namespace flexarm;

namespace {

constexpr double kT = 1e-3;

// the real-time calls (docs/embedding.md, "Configure outside, step inside")
static_assert(noexcept(std::declval<UdpArm&>().read(std::declval<Measurement&>(), std::declval<double&>())));
static_assert(noexcept(std::declval<UdpArm&>().write(0.0, 0.0)));
static_assert(noexcept(parse(nullptr, 0, std::declval<ArmPacket&>())));
static_assert(noexcept(encode(std::declval<const ArmPacket&>())));

// the fake arm: a loopback peer (tests/loopback_peer.hpp) that also reads the loop's commands
class FakeArm : public test_support::LoopbackPeer {
 public:
  FakeArm() { EXPECT_TRUE(bound()); }
  void send_bytes(const std::uint8_t* b, std::size_t n) { ASSERT_TRUE(LoopbackPeer::send_bytes(b, n)); }
  void send(const ArmPacket& p) {
    const ArmPacketBytes b = encode(p);
    send_bytes(b.data(), b.size());
  }
  void measurement(std::uint32_t k) { send(measurement_packet(k, kT * k, at_rest())); }
  // the command the loop sent (waits up to 1 s)
  ArmPacket command() {
    timeval tv{1, 0};
    setsockopt(fd(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    std::uint8_t b[128];
    const ssize_t n = recv(fd(), b, sizeof b, 0);
    ArmPacket p;
    EXPECT_EQ(parse(b, n < 0 ? 0 : static_cast<std::size_t>(n), p), ArmPacketError::Ok);
    EXPECT_EQ(p.kind, ArmPacketKind::Command);
    return p;
  }
  static Measurement at_rest() {
    Measurement m;
    m.theta = 0.6;  // off the reference's 0.62: a command that is not zero
    m.theta_d = m.w_tip = m.w_tip_d = m.w3_tip = 0;
    m.theta_dd = 0;
    return m;
  }
};

struct Loop {
  SimulationConfig cfg = load_config_string(
      "discretization: {method: chebyshev, nodes: 20}\nobserver: {type: pde}\ncontroller: {type: lqg}\n"
      "loop: {mode: sampled}\nsampling: {period: 1.0e-3}\ninitial: {theta: 0.6}\n"
      "reference: {type: constant, value: 0.62}\n");
  SpatialOperator<double> op = make_operator(cfg);
  RealTimePath<> path = make_realtime_path(cfg, op);
  Reference ref = make_reference(cfg.reference);
  FakeArm fake;
  UdpArm arm{UdpArmSettings{"127.0.0.1", fake.port(), kT, 0.02}};
  Loop() { fake.aim(arm.local_port()); }
  ArmSample<Eigen::Dynamic> sample() { return control_sample(arm, path, ref); }
};

void expect_counts(const ArmFaultCounts& f, long missed, long stale, long skipped, long malformed) {
  EXPECT_EQ(f.missed, missed);
  EXPECT_EQ(f.stale, stale);
  EXPECT_EQ(f.skipped, skipped);
  EXPECT_EQ(f.malformed, malformed);
  EXPECT_EQ(f.send_failed, 0);
}

// a sample without its measurement: NaN in, the safe command out (the last finite one,
// fault_action hold), the observer rejecting it, and that command sent for the sample
void expect_safe(Loop& L, const ArmSample<Eigen::Dynamic>& s, double last_tau, std::uint32_t seq) {
  EXPECT_FALSE(s.measured);
  EXPECT_TRUE(std::isnan(s.m.theta));
  EXPECT_EQ(s.u.fault, ControllerFault::NonFiniteInput);
  EXPECT_EQ(s.observer, ObserverStatus::RejectedMeasurement);
  EXPECT_EQ(s.u.tau, last_tau);
  EXPECT_NEAR(s.t, kT * seq, 1e-15);
  const ArmPacket c = L.fake.command();
  EXPECT_EQ(c.seq, seq);
  EXPECT_EQ(c.v[0], last_tau);
}

// samples 0 and 1 in order; the last command (not zero: a safe command that holds it is told
// from one that zeroes it)
double warm_up(Loop& L) {
  double tau = 0;
  for (std::uint32_t k = 0; k < 2; ++k) {
    L.fake.measurement(k);
    tau = L.sample().u.tau;
    L.fake.command();
  }
  EXPECT_NE(tau, 0.0);
  return tau;
}

}  // namespace

TEST(UdpArm, InOrderPacketsGiveTheirMeasurementsAndCommands) {
  Loop L;
  for (std::uint32_t k = 0; k < 3; ++k) {
    L.fake.measurement(k);
    const auto s = L.sample();
    ASSERT_TRUE(s.measured);
    EXPECT_EQ(s.m.theta, 0.6);
    EXPECT_EQ(s.t, kT * k);
    EXPECT_EQ(s.u.fault, ControllerFault::Ok);
    if (k > 0) {
      EXPECT_NE(s.u.tau, 0.0);  // the LQG answers the offset from the sample after the first
    }
    const ArmPacket c = L.fake.command();
    EXPECT_EQ(c.seq, k);
    EXPECT_EQ(c.t, kT * k);
    EXPECT_EQ(c.v[0], s.u.tau);
    EXPECT_EQ(c.v[1], s.u.F_b);
  }
  expect_counts(L.arm.faults(), 0, 0, 0, 0);
}

TEST(UdpArm, DroppedPacketGetsTheSafeCommand) {
  Loop L;
  const double tau1 = warm_up(L);
  // sample 2 dropped
  expect_safe(L, L.sample(), tau1, 2);
  expect_counts(L.arm.faults(), 1, 0, 0, 0);
  L.fake.measurement(3);  // the loop carries on
  const auto s = L.sample();
  EXPECT_TRUE(s.measured);
  EXPECT_EQ(s.u.fault, ControllerFault::Ok);
  EXPECT_EQ(L.fake.command().seq, 3u);
  expect_counts(L.arm.faults(), 1, 0, 0, 0);
}

TEST(UdpArm, DuplicatedPacketIsDiscarded) {
  Loop L;
  L.fake.measurement(0);
  L.fake.measurement(0);  // duplicated
  L.fake.measurement(1);
  EXPECT_TRUE(L.sample().measured);
  L.fake.command();
  const auto s = L.sample();  // the duplicate of 0 is skipped, 1 taken
  EXPECT_TRUE(s.measured);
  EXPECT_EQ(s.t, kT);
  EXPECT_EQ(L.fake.command().seq, 1u);
  expect_counts(L.arm.faults(), 0, 1, 0, 0);
  // a duplicate alone: the sample is missed, never answered with the old measurement
  L.fake.measurement(1);
  const double tau1 = s.u.tau;
  expect_safe(L, L.sample(), tau1, 2);
  expect_counts(L.arm.faults(), 1, 2, 0, 0);
}

TEST(UdpArm, ReorderedPacketsTakeTheNewestAndDiscardTheOlder) {
  Loop L;
  L.fake.measurement(0);
  EXPECT_TRUE(L.sample().measured);
  L.fake.command();
  L.fake.measurement(2);  // 2 before 1
  L.fake.measurement(1);
  L.fake.measurement(3);
  auto s = L.sample();
  EXPECT_TRUE(s.measured);
  EXPECT_EQ(s.t, 2 * kT);  // the newest; sample 1 is jumped over
  EXPECT_EQ(L.fake.command().seq, 2u);
  expect_counts(L.arm.faults(), 0, 0, 1, 0);
  s = L.sample();  // 1 arrives behind: discarded; then 3
  EXPECT_TRUE(s.measured);
  EXPECT_EQ(s.t, 3 * kT);
  EXPECT_EQ(L.fake.command().seq, 3u);
  expect_counts(L.arm.faults(), 0, 1, 1, 0);
}

TEST(UdpArm, LatePacketIsMissedThenDiscarded) {
  Loop L;
  const double tau1 = warm_up(L);
  expect_safe(L, L.sample(), tau1, 2);  // 2 comes after the timeout
  L.fake.measurement(2);
  L.fake.measurement(3);
  const auto s = L.sample();
  EXPECT_TRUE(s.measured);
  EXPECT_EQ(s.t, 3 * kT);
  EXPECT_EQ(L.fake.command().seq, 3u);
  expect_counts(L.arm.faults(), 1, 1, 0, 0);
}

TEST(UdpArm, MalformedPacketsAreCountedAndTheSampleGetsTheSafeCommand) {
  Loop L;
  const double tau1 = warm_up(L);
  ArmPacketBytes b = encode(measurement_packet(2, 2 * kT, FakeArm::at_rest()));
  b[30] ^= 1;  // corrupted on the way: the checksum fails
  L.fake.send_bytes(b.data(), b.size());
  b = encode(measurement_packet(2, 2 * kT, FakeArm::at_rest()));
  L.fake.send_bytes(b.data(), 40);  // truncated
  std::uint8_t big[200] = {};
  std::memcpy(big, b.data(), b.size());
  L.fake.send_bytes(big, sizeof big);  // too long
  Measurement nan = FakeArm::at_rest();
  nan.theta = std::nan("");
  L.fake.send(measurement_packet(2, 2 * kT, nan));  // a non-finite value
  L.fake.send(command_packet(2, 2 * kT, 5.0, 0.0));  // the wrong kind
  expect_safe(L, L.sample(), tau1, 2);
  expect_counts(L.arm.faults(), 1, 0, 0, 5);
}

TEST(UdpArm, AddressesAndSettingsAreChecked) {
  EXPECT_EQ(parse_arm_address("udp://127.0.0.1:5600").port, 5600);
  EXPECT_EQ(parse_arm_address("udp://127.0.0.1:5600").host, "127.0.0.1");
  for (const char* bad : {"tcp://127.0.0.1:5600", "udp://127.0.0.1", "udp://127.0.0.1:", "udp://:5600", "udp://127.0.0.1:0",
                          "udp://127.0.0.1:70000", "udp://127.0.0.1:56x0", "udp://localhost:5600"}) {
    try {
      parse_arm_address(bad);
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--arm"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(UdpArm(UdpArmSettings{"127.0.0.1", 5600, 0.0, 0.01}), std::invalid_argument);
  // nobody there: start() names the address
  FakeArm silent;  // bound, never answers
  UdpArm arm(UdpArmSettings{"127.0.0.1", silent.port(), kT, 0.01});
  try {
    arm.start(0.2);
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("udp://127.0.0.1:" + std::to_string(silent.port())), std::string::npos) << e.what();
  }
}
