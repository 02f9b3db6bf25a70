#pragma once
// The POSIX UDP helpers shared by the two ends of the arm link: UdpArm (the control loop's side,
// src/loop/udp_arm.cpp, in the real-time library) and serve_arm (the arm's side,
// src/loop/arm_server.cpp). Private to src/.
#include <netinet/in.h>

#include <string>

#include "flexarm/loop/arm_packet.hpp"

namespace flexarm::udp {

/// CLOCK_MONOTONIC in ns
long long now_ns() noexcept;
/// waits for the socket to become readable until deadline_ns; false at the deadline
bool wait_readable(int fd, long long deadline_ns) noexcept;
/// host:port as an IPv4 address; throws std::invalid_argument for a host that is not one
sockaddr_in ipv4(const std::string& host, int port);
/// "what: strerror(errno)"
std::string sys_error(const std::string& what);
/// a non-blocking UDP socket bound to local; throws std::runtime_error
int open_udp(const sockaddr_in& local);
/// the port a socket is bound to; throws std::runtime_error
int bound_port(int fd);
/// one datagram (MSG_TRUNC: its real length), parsed; -1 nothing there, 0 malformed, 1 ok
int receive_one(int fd, ArmPacket& p, sockaddr_in* from = nullptr) noexcept;
/// one packet; false if it was not sent whole
bool send_packet(int fd, const ArmPacket& p) noexcept;

}  // namespace flexarm::udp
