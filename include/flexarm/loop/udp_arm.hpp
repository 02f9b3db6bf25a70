#pragma once
/// @file udp_arm.hpp
/// An arm in another process over UDP (docs/embedding.md, "The arm interface"): UdpArm is the
/// control loop's side (flexarm-rt --arm udp://127.0.0.1:PORT), serve_arm() (loop/arm_server.hpp)
/// the arm's side (flexarm-sim serve-arm: the simulated arm of a configuration). One packet per sample each
/// way (loop/arm_packet.hpp): the arm sends the measurement of sample k, the loop answers with
/// the command of sample k, the arm holds it over the period and sends sample k + 1.
///
/// UdpArm::read() waits at most `timeout` for the measurement with the expected sequence
/// number, discarding (and counting) malformed packets and those of earlier samples; a newer one
/// is taken and the samples jumped over counted. Without its measurement the sample is missed:
/// read() returns false with an all-NaN measurement, so that the real-time path returns its safe
/// command (docs/embedding.md, "Faults"), and write() still sends that command for the sample.
/// POSIX sockets, IPv4; non-blocking, ppoll() for the wait.
#include <cstdint>
#include <string>

#include "flexarm/loop/arm.hpp"
#include "flexarm/loop/arm_packet.hpp"

namespace flexarm {

struct UdpArmSettings {
  std::string host = "127.0.0.1";  ///< the arm's IPv4 address
  int port = 0;                    ///< the arm's UDP port
  double period = 1e-3;            ///< the sample period T [s] (the time of a missed sample: the last + T)
  double timeout = 0.5e-3;         ///< how long read() waits for its measurement [s]
};

/// "udp://A.B.C.D:PORT" into host and port. Throws std::invalid_argument naming the problem.
UdpArmSettings parse_arm_address(const std::string& address);

class UdpArm final : public Arm {
 public:
  /// Opens a UDP socket on an ephemeral local port, connected to the arm (only its packets are
  /// received). Throws std::invalid_argument (settings) or std::runtime_error (socket). Not RT.
  explicit UdpArm(const UdpArmSettings& s);
  ~UdpArm() override;
  UdpArm(const UdpArm&) = delete;
  UdpArm& operator=(const UdpArm&) = delete;

  /// Start-up: sends a hello every 0.1 s until the arm's first measurement arrives (kept for
  /// the first read()). Throws std::runtime_error if none came within start_timeout. Not RT.
  void start(double start_timeout = 5.0);

  bool read(Measurement& m, double& t) noexcept override;
  void write(double tau, double F_b) noexcept override;
  ArmFaultCounts faults() const noexcept override { return faults_; }

  /// The local port (the arm answers to it). RT.
  int local_port() const noexcept { return local_port_; }
  /// The sequence number of the current sample (the last read). RT.
  std::uint32_t sample() const noexcept { return sample_; }

 private:
  // one packet within the deadline (CLOCK_MONOTONIC, ns); false on timeout
  bool receive(ArmPacket& p, long long deadline_ns) noexcept;

  UdpArmSettings s_;
  int fd_ = -1, local_port_ = 0;
  std::uint32_t next_ = 0, sample_ = 0;
  double t_ = 0;
  bool have_time_ = false, pending_ = false;
  ArmPacket first_;
  ArmFaultCounts faults_;
};

}  // namespace flexarm
