#pragma once
/// @file arm_packet.hpp
/// The packet between a control loop and an arm in another process (UdpArm, loop/udp_arm.hpp;
/// flexarm-sim serve-arm): 76 bytes, little-endian, fixed layout (docs/embedding.md, "The arm
/// interface"):
///
///   offset size  field
///        0    4  magic 0x50415846 ("FXAP" in memory)
///        4    2  version (kArmPacketVersion)
///        6    2  kind: 1 measurement (arm -> loop), 2 command (loop -> arm), 3 hello (loop -> arm, start)
///        8    4  sequence number: the sample index k
///       12    4  reserved, 0
///       16    8  sample time t [s] (IEEE 754 binary64)
///       24   48  six binary64 values: measurement theta, theta_d, w_tip, w_tip_d, w3_tip, theta_dd;
///                command tau, F_b, then four zeros; hello all zero
///       72    4  CRC-32 (IEEE 802.3, reflected, as zlib's crc32) of bytes 0..71
///
/// parse() accepts a packet only if it has exactly this size, the magic, the version, a known
/// kind, a zero reserved word, the checksum, and finite values (theta_dd may be NaN: "not
/// measured", as in Measurement). encode() and parse() are noexcept and allocation-free.
#include <array>
#include <cstddef>
#include <cstdint>

#include "flexarm/sensors/measurement.hpp"

namespace flexarm {

constexpr std::uint32_t kArmPacketMagic = 0x50415846u;
constexpr std::uint16_t kArmPacketVersion = 1;
constexpr std::size_t kArmPacketSize = 76;
using ArmPacketBytes = std::array<std::uint8_t, kArmPacketSize>;

enum class ArmPacketKind : std::uint16_t { Measurement = 1, Command = 2, Hello = 3 };

struct ArmPacket {
  ArmPacketKind kind = ArmPacketKind::Measurement;
  std::uint32_t seq = 0;
  double t = 0;
  std::array<double, 6> v{};  ///< the payload (layout above)
};

/// Why parse() rejected a packet (Ok: accepted).
enum class ArmPacketError : std::uint8_t { Ok, WrongSize, BadMagic, BadVersion, BadKind, BadReserved, BadChecksum, NonFinite };
const char* to_string(ArmPacketError e) noexcept;

/// CRC-32 (polynomial 0xEDB88320, initial and final XOR 0xFFFFFFFF) of n bytes. RT.
std::uint32_t crc32(const std::uint8_t* data, std::size_t n) noexcept;

/// The packet's bytes. RT.
ArmPacketBytes encode(const ArmPacket& p) noexcept;
/// The packet in n bytes at data, into out (untouched unless Ok). RT.
ArmPacketError parse(const std::uint8_t* data, std::size_t n, ArmPacket& out) noexcept;

/// A measurement packet of sample seq at time t. RT.
ArmPacket measurement_packet(std::uint32_t seq, double t, const Measurement& m) noexcept;
/// A command packet of sample seq at time t. RT.
ArmPacket command_packet(std::uint32_t seq, double t, double tau, double F_b) noexcept;
/// The measurement a measurement packet carries. RT.
Measurement packet_measurement(const ArmPacket& p) noexcept;

}  // namespace flexarm
