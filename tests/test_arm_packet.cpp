// The arm packet (loop/arm_packet.hpp): the byte layout against hand-written bytes, the CRC-32
// against its published check value, the round trip, and every rejection of parse().
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "flexarm/loop/arm_packet.hpp"

using namespace flexarm;

namespace {

Measurement sample_measurement() {
  Measurement m;
  m.theta = 0.62;
  m.theta_d = -1.25;
  m.w_tip = 3.5e-3;
  m.w_tip_d = -0.125;
  m.w3_tip = 42.0;
  m.theta_dd = -7.75;
  return m;
}

// the packet with its checksum recomputed after a change of its bytes
void reseal(ArmPacketBytes& b) {
  const std::uint32_t c = crc32(b.data(), 72);
  for (int i = 0; i < 4; ++i) b[72 + i] = static_cast<std::uint8_t>(c >> (8 * i));
}

}  // namespace

TEST(ArmPacket, Crc32IsTheIeeeCrc) {
  const char* check = "123456789";  // the CRC catalogue's check input: CRC-32 = 0xCBF43926
  EXPECT_EQ(crc32(reinterpret_cast<const std::uint8_t*>(check), 9), 0xCBF43926u);
  EXPECT_EQ(crc32(nullptr, 0), 0u);
}

TEST(ArmPacket, LittleEndianLayout) {
  const ArmPacketBytes b = encode(command_packet(0x01020304u, 1.0, -2.0, 0.5));
  ASSERT_EQ(b.size(), 76u);
  const std::uint8_t head[16] = {'F', 'X', 'A', 'P', 1, 0, 2, 0, 0x04, 0x03, 0x02, 0x01, 0, 0, 0, 0};
  EXPECT_EQ(std::memcmp(b.data(), head, 16), 0);
  // 1.0 = 0x3FF0000000000000, -2.0 = 0xC000000000000000, 0.5 = 0x3FE0000000000000, low byte first
  const std::uint8_t t[8] = {0, 0, 0, 0, 0, 0, 0xF0, 0x3F}, tau[8] = {0, 0, 0, 0, 0, 0, 0x00, 0xC0},
                     F[8] = {0, 0, 0, 0, 0, 0, 0xE0, 0x3F};
  EXPECT_EQ(std::memcmp(&b[16], t, 8), 0);
  EXPECT_EQ(std::memcmp(&b[24], tau, 8), 0);
  EXPECT_EQ(std::memcmp(&b[32], F, 8), 0);
  for (int i = 40; i < 72; ++i) EXPECT_EQ(b[i], 0) << i;
  const std::uint32_t c = crc32(b.data(), 72);
  EXPECT_EQ(b[72], c & 0xFF);
  EXPECT_EQ(b[75], c >> 24);
}

TEST(ArmPacket, RoundTripIsExact) {
  const Measurement m = sample_measurement();
  const ArmPacketBytes b = encode(measurement_packet(123456u, 0.001 * 7, m));
  ArmPacket p;
  ASSERT_EQ(parse(b.data(), b.size(), p), ArmPacketError::Ok);
  EXPECT_EQ(p.kind, ArmPacketKind::Measurement);
  EXPECT_EQ(p.seq, 123456u);
  EXPECT_EQ(p.t, 0.001 * 7);
  const Measurement r = packet_measurement(p);
  EXPECT_EQ(r.theta, m.theta);
  EXPECT_EQ(r.theta_d, m.theta_d);
  EXPECT_EQ(r.w_tip, m.w_tip);
  EXPECT_EQ(r.w_tip_d, m.w_tip_d);
  EXPECT_EQ(r.w3_tip, m.w3_tip);
  EXPECT_EQ(r.theta_dd, m.theta_dd);

  ArmPacket c;
  const ArmPacketBytes bc = encode(command_packet(9u, 2.5, -13.0625, 29.2));
  ASSERT_EQ(parse(bc.data(), bc.size(), c), ArmPacketError::Ok);
  EXPECT_EQ(c.kind, ArmPacketKind::Command);
  EXPECT_EQ(c.v[0], -13.0625);
  EXPECT_EQ(c.v[1], 29.2);
  // theta_dd NaN: "not measured" (Measurement's default), accepted in a measurement
  Measurement nodd = m;
  nodd.theta_dd = std::nan("");
  const ArmPacketBytes bn = encode(measurement_packet(1u, 0.0, nodd));
  ASSERT_EQ(parse(bn.data(), bn.size(), p), ArmPacketError::Ok);
  EXPECT_TRUE(std::isnan(packet_measurement(p).theta_dd));
}

TEST(ArmPacket, ParseRejectsEachDefect) {
  const ArmPacketBytes good = encode(measurement_packet(5u, 0.005, sample_measurement()));
  ArmPacket out;
  out.seq = 77;
  auto rejects = [&](ArmPacketBytes b, ArmPacketError e, std::size_t n = kArmPacketSize) {
    EXPECT_EQ(parse(b.data(), n, out), e) << to_string(e);
    EXPECT_EQ(out.seq, 77u);  // untouched
  };
  rejects(good, ArmPacketError::WrongSize, 75);
  rejects(good, ArmPacketError::WrongSize, 0);
  std::uint8_t longer[80] = {};
  std::memcpy(longer, good.data(), good.size());
  EXPECT_EQ(parse(longer, 80, out), ArmPacketError::WrongSize);
  EXPECT_EQ(parse(nullptr, kArmPacketSize, out), ArmPacketError::WrongSize);

  ArmPacketBytes b = good;
  b[0] = 'G';
  reseal(b);
  rejects(b, ArmPacketError::BadMagic);
  b = good;
  b[4] = 2;  // version 2
  reseal(b);
  rejects(b, ArmPacketError::BadVersion);
  for (std::uint8_t kind : {0, 4, 255}) {
    b = good;
    b[6] = kind;
    reseal(b);
    rejects(b, ArmPacketError::BadKind);
  }
  b = good;
  b[13] = 1;
  reseal(b);
  rejects(b, ArmPacketError::BadReserved);
  for (std::size_t i : {8u, 20u, 50u, 71u, 73u}) {  // one flipped bit anywhere: the checksum fails
    b = good;
    b[i] ^= 0x10;
    rejects(b, ArmPacketError::BadChecksum);
  }
  const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
  for (double bad : {inf, -inf, nan}) {
    Measurement m = sample_measurement();
    m.w_tip = bad;
    rejects(encode(measurement_packet(5u, 0.005, m)), ArmPacketError::NonFinite);
    rejects(encode(measurement_packet(5u, bad, sample_measurement())), ArmPacketError::NonFinite);
    rejects(encode(command_packet(5u, 0.005, bad, 0.0)), ArmPacketError::NonFinite);
    rejects(encode(command_packet(5u, 0.005, 0.0, bad)), ArmPacketError::NonFinite);
  }
  Measurement m = sample_measurement();
  m.theta_dd = inf;  // NaN means "not measured"; infinity is a defect
  rejects(encode(measurement_packet(5u, 0.005, m)), ArmPacketError::NonFinite);
  ArmPacket cmd = command_packet(5u, 0.005, 1.0, 1.0);
  cmd.v[5] = nan;  // only a measurement's theta_dd may be NaN
  rejects(encode(cmd), ArmPacketError::NonFinite);
}
