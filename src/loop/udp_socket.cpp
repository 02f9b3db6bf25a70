// The POSIX UDP helpers of both ends of the arm link (loop/udp_socket.hpp).
#include "loop/udp_socket.hpp"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace flexarm::udp {

long long now_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return 1000000000LL * t.tv_sec + t.tv_nsec;
}

// waits for the socket to become readable until deadline_ns; false at the deadline
bool wait_readable(int fd, long long deadline_ns) noexcept {
  const long long left = deadline_ns - now_ns();
  if (left <= 0) return false;
  pollfd p{fd, POLLIN, 0};
  timespec ts{static_cast<time_t>(left / 1000000000LL), static_cast<long>(left % 1000000000LL)};
  const int r = ppoll(&p, 1, &ts, nullptr);
  return r > 0 || (r < 0 && errno == EINTR);
}

sockaddr_in ipv4(const std::string& host, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1)
    throw std::invalid_argument("arm address: '" + host + "' is not an IPv4 address (e.g. 127.0.0.1)");
  return a;
}

std::string sys_error(const std::string& what) { return what + ": " + std::strerror(errno); }

int open_udp(const sockaddr_in& local) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error(sys_error("arm: socket()"));
  if (bind(fd, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    const std::string e = sys_error("arm: bind() to port " + std::to_string(ntohs(local.sin_port)));
    close(fd);
    throw std::runtime_error(e);
  }
  return fd;
}

int bound_port(int fd) {
  sockaddr_in a{};
  socklen_t n = sizeof a;
  if (getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n) != 0) throw std::runtime_error(sys_error("arm: getsockname()"));
  return ntohs(a.sin_port);
}

// one datagram (MSG_TRUNC: its real length), parsed; -1 nothing there, 0 malformed, 1 ok
int receive_one(int fd, ArmPacket& p, sockaddr_in* from) noexcept {
  std::uint8_t buf[2 * kArmPacketSize];
  socklen_t n = sizeof(sockaddr_in);
  const ssize_t len = recvfrom(fd, buf, sizeof buf, MSG_DONTWAIT | MSG_TRUNC, reinterpret_cast<sockaddr*>(from),
                               from ? &n : nullptr);
  if (len < 0) return -1;  // EAGAIN, or an ICMP error of the connected peer (reported once): nothing to read
  return parse(buf, static_cast<std::size_t>(len), p) == ArmPacketError::Ok ? 1 : 0;
}

bool send_packet(int fd, const ArmPacket& p) noexcept {
  const ArmPacketBytes b = encode(p);
  return send(fd, b.data(), b.size(), MSG_DONTWAIT | MSG_NOSIGNAL) == static_cast<ssize_t>(b.size());
}

}  // namespace flexarm::udp
