// The arm's side of the UDP arm link: the simulated arm of a configuration served on loopback
// (loop/arm_server.hpp, docs/embedding.md).
#include "flexarm/loop/arm_server.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "flexarm/loop/arm_loop.hpp"
#include "loop/udp_socket.hpp"

namespace flexarm {

using namespace udp;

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
