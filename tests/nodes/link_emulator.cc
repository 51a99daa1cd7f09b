// A userspace link emulator for the multi-host tests, because this machine's kernel has no
// sch_netem (docs/results/scaling.md). It joins network namespaces through one TAP device each and
// switches Ethernet frames between them (a learning switch: unicast to the port that sent from the
// destination MAC, broadcast, multicast and unknown destinations to every other port). Each port
// shapes what it sends to its namespace as netem + a bandwidth cap would on that host's link:
// a frame is lost with probability --loss, else it waits for the link (--rate-mbit, FIFO, tail
// drop beyond --queue-ms of backlog) and then --delay-ms more. So a frame between two hosts sees
// one delay, one loss draw and the receiver's rate.
//
//   link_emulator --delay-ms 2 --loss 0.01 --rate-mbit 100 --port NS:DEV --port NS:DEV ...
//
// Each DEV is created inside its namespace NS (/run/netns/NS, as `ip netns add` makes it), so
// nothing appears in the caller's own namespace; the caller addresses the devices and sets them up.
// Prints "ready" once every device exists; on SIGTERM or SIGINT prints each port's counts, one
// line each ("port NS:DEV frames_in F bytes_in B frames_out F bytes_out B lost L queue_drops Q"),
// and exits 0.
#include <fcntl.h>
#include <linux/if.h>
#include <linux/if_tun.h>
#include <poll.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <random>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

volatile std::sig_atomic_t stop_requested = 0;
void request_stop(int) { stop_requested = 1; }

struct Frame {
  Clock::time_point due;
  std::vector<std::uint8_t> bytes;
};

struct Port {
  std::string name;  // NS:DEV
  int fd = -1;
  std::deque<Frame> queue;        // due times ascending: FIFO behind one link
  Clock::time_point link_free{};  // when the link has sent what is queued
  std::uint64_t frames_in = 0, bytes_in = 0, frames_out = 0, bytes_out = 0, lost = 0, queue_drops = 0;
};

std::runtime_error os_error(const std::string& what) { return std::runtime_error(what + ": " + std::strerror(errno)); }

// Opens a TAP device named dev inside the network namespace ns; the fd keeps working after this
// thread returns to its own namespace.
int open_tap_in(const std::string& ns, const std::string& dev) {
  if (dev.empty() || dev.size() >= IFNAMSIZ)
    throw std::runtime_error("device name '" + dev + "' must be 1-15 characters");
  const int own = open("/proc/self/ns/net", O_RDONLY | O_CLOEXEC);
  if (own < 0) throw os_error("cannot open /proc/self/ns/net");
  const std::string path = "/run/netns/" + ns;
  const int target = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (target < 0) throw os_error("cannot open network namespace " + path);
  if (setns(target, CLONE_NEWNET) != 0) throw os_error("cannot enter network namespace " + ns);
  const int fd = open("/dev/net/tun", O_RDWR | O_NONBLOCK | O_CLOEXEC);
  const int open_errno = errno;
  ifreq req{};
  int ioctl_errno = 0;
  if (fd >= 0) {
    req.ifr_flags = IFF_TAP | IFF_NO_PI;
    std::strncpy(req.ifr_name, dev.c_str(), IFNAMSIZ - 1);
    if (ioctl(fd, TUNSETIFF, &req) != 0) ioctl_errno = errno;
  }
  if (setns(own, CLONE_NEWNET) != 0) throw os_error("cannot return to this process's network namespace");
  close(own);
  close(target);
  if (fd < 0) {
    errno = open_errno;
    throw os_error("cannot open /dev/net/tun");
  }
  if (ioctl_errno != 0) {
    errno = ioctl_errno;
    throw os_error("cannot create TAP device " + dev + " in " + ns);
  }
  return fd;
}

std::uint64_t mac_at(const std::uint8_t* p) {
  std::uint64_t m = 0;
  for (int i = 0; i < 6; ++i) m = (m << 8) | p[i];
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Joins network namespaces through TAP devices with netem-like delay, loss and a rate cap"};
  double delay_ms = 0, loss = 0, rate_mbit = 0, queue_ms = 200;
  std::uint64_t seed = 1;
  std::vector<std::string> specs;
  app.add_option("--delay-ms", delay_ms, "one-way delay added to every frame")->check(CLI::Range(0.0, 10000.0));
  app.add_option("--loss", loss, "probability that a frame is dropped")->check(CLI::Range(0.0, 1.0));
  app.add_option("--rate-mbit", rate_mbit, "each host's link rate in Mbit/s (0: unlimited)")
      ->check(CLI::Range(0.0, 100000.0));
  app.add_option("--queue-ms", queue_ms, "backlog beyond which a port drops frames (at the rate)")
      ->check(CLI::Range(0.0, 10000.0));
  app.add_option("--seed", seed, "seed of the loss draws");
  app.add_option("--port", specs, "NS:DEV, a TAP device DEV created in network namespace NS")->required();
  CLI11_PARSE(app, argc, argv);
  if (specs.size() < 2) {
    std::fprintf(stderr, "link_emulator: needs at least two --port\n");
    return 2;
  }

  std::vector<Port> ports;
  try {
    for (const std::string& spec : specs) {
      const auto colon = spec.find(':');
      if (colon == std::string::npos) throw std::runtime_error("--port '" + spec + "' is not NS:DEV");
      Port p;
      p.name = spec;
      p.fd = open_tap_in(spec.substr(0, colon), spec.substr(colon + 1));
      ports.push_back(std::move(p));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "link_emulator: %s\n", e.what());
    return 1;
  }
  struct sigaction sa {};
  sa.sa_handler = request_stop;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  std::printf("ready\n");
  std::fflush(stdout);

  const auto delay = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(delay_ms));
  const auto max_backlog =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(queue_ms));
  const double ns_per_byte = rate_mbit > 0 ? 8e3 / rate_mbit : 0;  // 8 bits / (rate_mbit * 1e6 bit/s), in ns
  std::mt19937_64 rng(seed);
  std::bernoulli_distribution drop(loss);
  std::unordered_map<std::uint64_t, std::size_t> port_of_mac;
  std::vector<pollfd> fds(ports.size());
  for (std::size_t i = 0; i < ports.size(); ++i) fds[i] = {ports[i].fd, POLLIN, 0};
  std::array<std::uint8_t, 65536> buf{};

  auto send_to = [&](std::size_t j, const std::uint8_t* data, std::size_t n, Clock::time_point now) {
    Port& out = ports[j];
    if (drop(rng)) {
      ++out.lost;
      return;
    }
    const auto start = std::max(now, out.link_free);
    if (start - now > max_backlog) {
      ++out.queue_drops;
      return;
    }
    out.link_free = start + std::chrono::nanoseconds(static_cast<std::int64_t>(ns_per_byte * static_cast<double>(n)));
    out.queue.push_back({out.link_free + delay, std::vector<std::uint8_t>(data, data + n)});
  };

  while (!stop_requested) {
    auto now = Clock::now();
    Clock::time_point next = now + std::chrono::milliseconds(100);
    for (const Port& p : ports)
      if (!p.queue.empty()) next = std::min(next, p.queue.front().due);
    const auto wait = std::max(Clock::duration::zero(), next - now);
    const timespec ts{static_cast<time_t>(std::chrono::duration_cast<std::chrono::seconds>(wait).count()),
                      static_cast<long>((wait % std::chrono::seconds(1)) / std::chrono::nanoseconds(1))};
    if (ppoll(fds.data(), fds.size(), &ts, nullptr) < 0 && errno != EINTR) {
      std::perror("link_emulator: ppoll");
      return 1;
    }
    now = Clock::now();
    for (std::size_t i = 0; i < ports.size(); ++i) {
      if (!(fds[i].revents & POLLIN)) continue;
      for (;;) {
        const ssize_t n = read(ports[i].fd, buf.data(), buf.size());
        if (n < 0) break;      // EAGAIN: drained
        if (n < 14) continue;  // not an Ethernet frame
        ++ports[i].frames_in;
        ports[i].bytes_in += static_cast<std::uint64_t>(n);
        const std::uint8_t* dst = buf.data();
        const std::uint8_t* src = buf.data() + 6;
        if (!(src[0] & 1)) port_of_mac[mac_at(src)] = i;
        const auto known = (dst[0] & 1) ? port_of_mac.end() : port_of_mac.find(mac_at(dst));
        if (known != port_of_mac.end()) {
          if (known->second != i) send_to(known->second, buf.data(), static_cast<std::size_t>(n), now);
        } else {
          for (std::size_t j = 0; j < ports.size(); ++j)
            if (j != i) send_to(j, buf.data(), static_cast<std::size_t>(n), now);
        }
      }
    }
    for (Port& p : ports) {
      while (!p.queue.empty() && p.queue.front().due <= now) {
        const Frame& f = p.queue.front();
        if (write(p.fd, f.bytes.data(), f.bytes.size()) == static_cast<ssize_t>(f.bytes.size())) {
          ++p.frames_out;
          p.bytes_out += f.bytes.size();
        } else {
          ++p.queue_drops;  // the namespace's side is not up, or its queue is full
        }
        p.queue.pop_front();
      }
    }
  }
  for (const Port& p : ports)
    std::printf("port %s frames_in %llu bytes_in %llu frames_out %llu bytes_out %llu lost %llu queue_drops %llu\n",
                p.name.c_str(), static_cast<unsigned long long>(p.frames_in),
                static_cast<unsigned long long>(p.bytes_in), static_cast<unsigned long long>(p.frames_out),
                static_cast<unsigned long long>(p.bytes_out), static_cast<unsigned long long>(p.lost),
                static_cast<unsigned long long>(p.queue_drops));
  return 0;
}
