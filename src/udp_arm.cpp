#include "flexarm/loop/udp_arm.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "flexarm/loop/arm_loop.hpp"

namespace flexarm {

namespace {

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
int receive_one(int fd, ArmPacket& p, sockaddr_in* from = nullptr) noexcept {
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

}  // namespace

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

ArmServerReport serve_arm(const SimulationConfig& cfg, const ArmServerSettings& s,
                          const std::function<void(int port)>& on_listening) {
  check_sampled_arm_config(cfg);
  if (s.port < 0 || s.port > 65535) throw std::invalid_argument("serve-arm: --port " + std::to_string(s.port) + " is not in 0..65535");
  if (s.samples < 0) throw std::invalid_argument("serve-arm: --samples must be >= 0");
  if (!(s.command_timeout > 0)) throw std::invalid_argument("serve-arm: the command timeout must be > 0 s");
  // the arm first (configuration errors before the socket)
  const SpatialOperator<double> op = make_operator(cfg);
  RealTimePath<> path = make_realtime_path(cfg, op);  // its sensor stage is the arm's sensors
  Plant plant(Model(arm_parameters(cfg)), op, cfg.integrator);
  SimulatedArm<> arm(plant, path, cfg);

  ArmServerReport rep;
  const int fd = open_udp(ipv4("127.0.0.1", s.port));
  struct Closer {
    int fd;
    ~Closer() { close(fd); }
  } closer{fd};
  rep.port = bound_port(fd);
  if (on_listening) on_listening(rep.port);

  // the loop's hello: its address becomes the only peer
  const long long start_end = now_ns() + static_cast<long long>(s.start_timeout * 1e9);
  sockaddr_in client{};
  for (bool hello = false; !hello;) {
    if (!wait_readable(fd, start_end) && now_ns() >= start_end)
      throw std::runtime_error("serve-arm: no hello from a control loop within " + std::to_string(std::lround(s.start_timeout)) + " s");
    ArmPacket p;
    const int r = receive_one(fd, p, &client);
    if (r == 0) ++rep.malformed;
    hello = r == 1 && p.kind == ArmPacketKind::Hello;
  }
  if (connect(fd, reinterpret_cast<const sockaddr*>(&client), sizeof client) != 0)
    throw std::runtime_error(sys_error("serve-arm: connect() to the control loop"));

  const long quiet_limit = std::max(1L, std::lround(s.quiet_stop / s.command_timeout));
  long quiet = 0;
  double tau = 0, F_b = 0;  // held over a sample whose command is missing
  for (long k = 0; s.samples == 0 || k < s.samples; ++k) {
    Measurement m;
    double t = 0;
    arm.read(m, t);
    send_packet(fd, measurement_packet(static_cast<std::uint32_t>(k), t, m));
    const long long end = now_ns() + static_cast<long long>(s.command_timeout * 1e9);
    bool got = false;
    while (!got) {
      ArmPacket p;
      const int r = receive_one(fd, p);
      if (r < 0) {
        if (!wait_readable(fd, end)) break;
        continue;
      }
      if (r == 0 || p.kind == ArmPacketKind::Measurement) {
        ++rep.malformed;
      } else if (p.kind == ArmPacketKind::Hello) {
        // the loop's start-up repeats its hello until the first measurement arrives
      } else if (p.seq != static_cast<std::uint32_t>(k)) {
        ++rep.stale;
      } else {
        tau = p.v[0];
        F_b = p.v[1];
        got = true;
      }
    }
    rep.samples = k + 1;
    if (got) {
      ++rep.commands;
      quiet = 0;
    } else {
      ++rep.missing;
      if (++quiet >= quiet_limit) break;  // the loop has gone
    }
    arm.write(tau, F_b);
    arm.advance();
  }
  return rep;
}

}  // namespace flexarm
