#include "flexarm/loop/arm_packet.hpp"

#include <cmath>
#include <cstring>

namespace flexarm {

namespace {

constexpr std::array<std::uint32_t, 256> crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = crc_table();

// little-endian fields, whatever the host's byte order
void put_u16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_f64(std::uint8_t* p, double d) noexcept {
  std::uint64_t v;
  std::memcpy(&v, &d, sizeof v);
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint16_t get_u16(const std::uint8_t* p) noexcept { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
double get_f64(const std::uint8_t* p) noexcept {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  double d;
  std::memcpy(&d, &v, sizeof d);
  return d;
}

}  // namespace

const char* to_string(ArmPacketError e) noexcept {
  switch (e) {
    case ArmPacketError::Ok: return "ok";
    case ArmPacketError::WrongSize: return "wrong size";
    case ArmPacketError::BadMagic: return "bad magic";
    case ArmPacketError::BadVersion: return "unsupported version";
    case ArmPacketError::BadKind: return "unknown kind";
    case ArmPacketError::BadReserved: return "reserved field not zero";
    case ArmPacketError::BadChecksum: return "checksum mismatch";
    case ArmPacketError::NonFinite: return "non-finite value";
  }
  return "?";
}

std::uint32_t crc32(const std::uint8_t* data, std::size_t n) noexcept {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) c = kCrcTable[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

ArmPacketBytes encode(const ArmPacket& p) noexcept {
  ArmPacketBytes b{};
  put_u32(&b[0], kArmPacketMagic);
  put_u16(&b[4], kArmPacketVersion);
  put_u16(&b[6], static_cast<std::uint16_t>(p.kind));
  put_u32(&b[8], p.seq);
  put_u32(&b[12], 0);
  put_f64(&b[16], p.t);
  for (std::size_t i = 0; i < p.v.size(); ++i) put_f64(&b[24 + 8 * i], p.v[i]);
  put_u32(&b[72], crc32(b.data(), 72));
  return b;
}

ArmPacketError parse(const std::uint8_t* data, std::size_t n, ArmPacket& out) noexcept {
  if (data == nullptr || n != kArmPacketSize) return ArmPacketError::WrongSize;
  if (get_u32(data) != kArmPacketMagic) return ArmPacketError::BadMagic;
  if (get_u16(data + 4) != kArmPacketVersion) return ArmPacketError::BadVersion;
  if (get_u32(data + 72) != crc32(data, 72)) return ArmPacketError::BadChecksum;
  const std::uint16_t kind = get_u16(data + 6);
  if (kind < 1 || kind > 3) return ArmPacketError::BadKind;
  if (get_u32(data + 12) != 0) return ArmPacketError::BadReserved;
  ArmPacket p;
  p.kind = static_cast<ArmPacketKind>(kind);
  p.seq = get_u32(data + 8);
  p.t = get_f64(data + 16);
  for (std::size_t i = 0; i < p.v.size(); ++i) p.v[i] = get_f64(data + 24 + 8 * i);
  if (!std::isfinite(p.t)) return ArmPacketError::NonFinite;
  for (std::size_t i = 0; i < p.v.size(); ++i) {
    const bool theta_dd = p.kind == ArmPacketKind::Measurement && i == 5;  // NaN: not measured
    if (!std::isfinite(p.v[i]) && !(theta_dd && std::isnan(p.v[i]))) return ArmPacketError::NonFinite;
  }
  out = p;
  return ArmPacketError::Ok;
}

ArmPacket measurement_packet(std::uint32_t seq, double t, const Measurement& m) noexcept {
  ArmPacket p;
  p.kind = ArmPacketKind::Measurement;
  p.seq = seq;
  p.t = t;
  p.v = {m.theta, m.theta_d, m.w_tip, m.w_tip_d, m.w3_tip, m.theta_dd};
  return p;
}

ArmPacket command_packet(std::uint32_t seq, double t, double tau, double F_b) noexcept {
  ArmPacket p;
  p.kind = ArmPacketKind::Command;
  p.seq = seq;
  p.t = t;
  p.v = {tau, F_b, 0, 0, 0, 0};
  return p;
}

Measurement packet_measurement(const ArmPacket& p) noexcept {
  Measurement m;
  m.theta = p.v[0];
  m.theta_d = p.v[1];
  m.w_tip = p.v[2];
  m.w_tip_d = p.v[3];
  m.w3_tip = p.v[4];
  m.theta_dd = p.v[5];
  return m;
}

}  // namespace flexarm
