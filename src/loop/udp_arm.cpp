#include "flexarm/loop/udp_arm.hpp"

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "loop/udp_socket.hpp"

namespace flexarm {

using namespace udp;

UdpArmSettings parse_arm_address(const std::string& address) {
  const std::string scheme = "udp://";
  if (address.compare(0, scheme.size(), scheme) != 0)
    throw std::invalid_argument("--arm: '" + address + "' is neither 'sim' nor 'udp://HOST:PORT'");
  const std::string rest = address.substr(scheme.size());
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == rest.size())
    throw std::invalid_argument("--arm: '" + address + "' has no HOST:PORT (e.g. udp://127.0.0.1:5600)");
  UdpArmSettings s;
  s.host = rest.substr(0, colon);
  const std::string port = rest.substr(colon + 1);
  if (port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5 || std::stoi(port) < 1 ||
      std::stoi(port) > 65535)
    throw std::invalid_argument("--arm: port '" + port + "' of '" + address + "' is not in 1..65535");
  s.port = std::stoi(port);
  try {
    ipv4(s.host, s.port);  // checks the host
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--arm: ") + e.what());
  }
  return s;
}

UdpArm::UdpArm(const UdpArmSettings& s) : s_(s) {
  if (s.port < 1 || s.port > 65535) throw std::invalid_argument("UdpArm: port " + std::to_string(s.port) + " is not in 1..65535");
  if (!(s.period > 0) || !std::isfinite(s.period)) throw std::invalid_argument("UdpArm: the period must be > 0");
  if (!(s.timeout >= 0) || !std::isfinite(s.timeout)) throw std::invalid_argument("UdpArm: the timeout must be >= 0 s");
  const sockaddr_in peer = ipv4(s.host, s.port);
  fd_ = open_udp(ipv4("0.0.0.0", 0));
  if (connect(fd_, reinterpret_cast<const sockaddr*>(&peer), sizeof peer) != 0) {
    const std::string e = sys_error("UdpArm: connect() to " + s.host + ":" + std::to_string(s.port));
    close(fd_);
    throw std::runtime_error(e);
  }
  local_port_ = bound_port(fd_);
}

UdpArm::~UdpArm() {
  if (fd_ >= 0) close(fd_);
}

void UdpArm::start(double start_timeout) {
  const long long end = now_ns() + static_cast<long long>(start_timeout * 1e9);
  ArmPacket hello;
  hello.kind = ArmPacketKind::Hello;
  while (now_ns() < end) {
    send_packet(fd_, hello);
    const long long until = std::min(end, now_ns() + 100000000LL);
    ArmPacket p;
    while (receive(p, until)) {
      if (p.kind == ArmPacketKind::Measurement && p.seq == 0) {
        first_ = p;
        pending_ = true;
        return;
      }
    }
  }
  char within[32];
  std::snprintf(within, sizeof within, "%g", start_timeout);
  throw std::runtime_error("no arm answered at udp://" + s_.host + ":" + std::to_string(s_.port) + " within " + within +
                           " s (is flexarm-sim serve-arm running?)");
}

bool UdpArm::receive(ArmPacket& p, long long deadline_ns) noexcept {
  for (;;) {
    const int r = receive_one(fd_, p);
    if (r == 1) return true;
    if (r == 0) {
      ++faults_.malformed;
      continue;
    }
    if (!wait_readable(fd_, deadline_ns)) return false;
  }
}

bool UdpArm::read(Measurement& m, double& t) noexcept {
  const long long deadline = now_ns() + static_cast<long long>(s_.timeout * 1e9);
  ArmPacket p;
  for (;;) {
    if (pending_) {
      p = first_;
      pending_ = false;
    } else if (!receive(p, deadline)) {
      break;
    }
    if (p.kind != ArmPacketKind::Measurement) {
      ++faults_.malformed;  // a command or hello from the arm: not what it sends
      continue;
    }
    if (p.seq < next_) {  // an earlier sample's: duplicated or late
      ++faults_.stale;
      continue;
    }
    faults_.skipped += static_cast<long>(p.seq - next_);  // newer: the ones between were lost or are behind
    sample_ = p.seq;
    next_ = p.seq + 1;
    t = t_ = p.t;
    have_time_ = true;
    m = packet_measurement(p);
    return true;
  }
  ++faults_.missed;  // the sample without its measurement: NaN, the path's safe command
  sample_ = next_++;
  t_ = have_time_ ? t_ + s_.period : s_.period * static_cast<double>(sample_);
  have_time_ = true;
  t = t_;
  m = missing_measurement();
  return false;
}

void UdpArm::write(double tau, double F_b) noexcept {
  if (!send_packet(fd_, command_packet(sample_, t_, tau, F_b))) ++faults_.send_failed;
}

}  // namespace flexarm
