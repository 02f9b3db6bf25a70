#pragma once
// The far end of a UdpArm in the tests (loop/udp_arm.hpp): a UDP socket bound to an ephemeral
// port of 127.0.0.1 that sends packets to the arm's port. Shared by tests/test_udp_arm.cpp (a
// fake arm) and tests/realtime/test_udp_arm_allocations.cpp; send() neither allocates nor
// asserts, so it can run inside the allocation counters.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>

#include "flexarm/loop/arm_packet.hpp"

namespace flexarm::test_support {

class LoopbackPeer {
 public:
  LoopbackPeer() {
    fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bound_ = fd_ >= 0 && bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    socklen_t n = sizeof a;
    if (bound_) getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n);
    port_ = ntohs(a.sin_port);
  }
  ~LoopbackPeer() {
    if (fd_ >= 0) close(fd_);
  }
  LoopbackPeer(const LoopbackPeer&) = delete;
  LoopbackPeer& operator=(const LoopbackPeer&) = delete;

  bool bound() const { return bound_; }  ///< the socket is bound (its port is valid)
  int fd() const { return fd_; }
  int port() const { return port_; }
  /// the port packets go to (the UdpArm's local_port())
  void aim(int arm_port) {
    to_.sin_family = AF_INET;
    to_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    to_.sin_port = htons(static_cast<std::uint16_t>(arm_port));
  }
  /// true if the datagram went out whole
  bool send_bytes(const std::uint8_t* b, std::size_t n) const {
    return sendto(fd_, b, n, 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_) == static_cast<ssize_t>(n);
  }
  bool send(const ArmPacketBytes& b) const { return send_bytes(b.data(), b.size()); }
  bool send(const ArmPacket& p) const { return send(encode(p)); }

 private:
  int fd_ = -1, port_ = 0;
  bool bound_ = false;
  sockaddr_in to_{};
};

}  // namespace flexarm::test_support
