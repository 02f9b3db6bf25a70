// Fuzz target: the arm packet parser (loop/arm_packet.hpp, parse()), what UdpArm and serve-arm
// run on every datagram. Properties: parse never crashes and accepts only packets of exactly
// kArmPacketSize bytes; an accepted packet has a known kind, finite time and values (a
// measurement's theta_dd may be NaN), and encodes back to the same bytes.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "flexarm/loop/arm_packet.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  flexarm::ArmPacket p;
  const flexarm::ArmPacketError e = flexarm::parse(data, size, p);
  if (flexarm::to_string(e) == nullptr) flexarm_fuzz::property_failed("no text for a parse error");
  if (e != flexarm::ArmPacketError::Ok) return 0;
  if (size != flexarm::kArmPacketSize) flexarm_fuzz::property_failed("accepted a packet of the wrong size");
  const auto kind = static_cast<std::uint16_t>(p.kind);
  if (kind < 1 || kind > 3) flexarm_fuzz::property_failed("accepted an unknown kind");
  if (!std::isfinite(p.t)) flexarm_fuzz::property_failed("accepted a non-finite time");
  for (std::size_t i = 0; i < p.v.size(); ++i) {
    const bool nan_ok = p.kind == flexarm::ArmPacketKind::Measurement && i == 5 && std::isnan(p.v[i]);
    if (!std::isfinite(p.v[i]) && !nan_ok) flexarm_fuzz::property_failed("accepted a non-finite value");
  }
  const flexarm::ArmPacketBytes b = flexarm::encode(p);
  // a NaN's payload bits survive memcpy; the round trip is byte-exact
  if (std::memcmp(b.data(), data, size) != 0) flexarm_fuzz::property_failed("an accepted packet does not encode back to its bytes");
  return 0;
}
