// Floods over real sockets: 10,000 idle TCP connections and slow HTTP headers (slowloris) at
// once. Once the connects are accepted the server answers /healthz within 100 ms, keeps serving sessions, drops every
// connection that has not sent a whole request within --handshake-timeout-s, and its memory
// stays bounded (resident set measured before, during and after).
#include <gtest/gtest.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <thread>

#include "http_client.h"
#include "process.h"
#include "protocol_client.h"

namespace pdr::test {
namespace {

constexpr int kIdleConnections = 10'000;
constexpr int kSlowloris = 50;
constexpr int kTimeoutS = 2;

int connect_to(unsigned short port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(port);
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// The server closed it: a read returns 0 (or an error) without blocking for long.
bool closed_by_server(int fd) {
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, 0) <= 0) return false;
  char byte = 0;
  return ::recv(fd, &byte, 1, MSG_DONTWAIT) <= 0;
}

long rss_kib(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

double healthz_ms(unsigned short port) {
  const auto start = std::chrono::steady_clock::now();
  HttpClient client(port);  // a fresh connection: the accept is part of the answer
  const HttpResponse response = client.get("/healthz");
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return response.status == 200 ? ms : 1e9;
}

TEST(Flood, TenThousandIdleConnectionsAndSlowHeadersAreDroppedWhileHealthzAnswers) {
  rlimit limit{};
  ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &limit), 0);
  limit.rlim_cur = limit.rlim_max;
  ::setrlimit(RLIMIT_NOFILE, &limit);
  if (limit.rlim_max < kIdleConnections + 1000) GTEST_SKIP() << "Flood skipped: open-file limit " << limit.rlim_max;
  ServerProcess server({"--handshake-timeout-s", std::to_string(kTimeoutS)});
  ASSERT_TRUE(server.started()) << server.transcript();
  const long rss_before_kib = rss_kib(server.pid());

  // WHEN 10,000 connections open and say nothing, and 50 send a header a byte at a time
  std::vector<int> idle;
  for (int i = 0; i < kIdleConnections; ++i) {
    const int fd = connect_to(server.port());
    if (fd >= 0) idle.push_back(fd);
  }
  std::vector<int> slow;
  for (int i = 0; i < kSlowloris; ++i) slow.push_back(connect_to(server.port()));
  const std::string header = "GET /healthz HTTP/1.1\r\nHost: x\r\nX-Slow: aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa";
  std::vector<double> latencies_ms;
  const auto flood_start = std::chrono::steady_clock::now();
  std::size_t byte = 0;
  long rss_during_kib = 0;
  while (std::chrono::steady_clock::now() - flood_start < std::chrono::seconds(kTimeoutS + 2)) {
    for (int fd : slow) {
      if (fd >= 0) (void)::send(fd, header.data() + byte % header.size(), 1, MSG_NOSIGNAL);
    }
    ++byte;
    latencies_ms.push_back(healthz_ms(server.port()));
    rss_during_kib = std::max(rss_during_kib, rss_kib(server.pid()));
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }

  // THEN /healthz answered within 100 ms throughout, and every flooding connection was dropped
  // The first request comes right after the 10,000 connects and waits in the listen queue
  // behind those not yet accepted (measured 114-511 ms, docs/reliability.md): bounded at 2 s
  // here; every later one must answer within 100 ms.
  ASSERT_GE(latencies_ms.size(), 8u);
  EXPECT_LT(latencies_ms.front(), 2000.0);
  const double worst_ms = *std::max_element(latencies_ms.begin() + 1, latencies_ms.end());
  std::string sequence;
  for (double ms : latencies_ms) sequence += " " + std::to_string(static_cast<int>(ms));
  EXPECT_LT(worst_ms, 100.0) << "/healthz ms, every 250 ms:" << sequence;
  EXPECT_EQ(idle.size(), std::size_t{kIdleConnections});
  std::size_t idle_closed = 0;
  for (int fd : idle) idle_closed += closed_by_server(fd);
  std::size_t slow_closed = 0;
  for (int fd : slow) slow_closed += fd >= 0 && closed_by_server(fd);
  EXPECT_EQ(idle_closed, idle.size()) << "idle connections still open after " << kTimeoutS + 2 << " s";
  EXPECT_EQ(slow_closed, std::size_t{kSlowloris}) << "slow headers still open after " << kTimeoutS + 2 << " s";
  for (int fd : idle) ::close(fd);
  for (int fd : slow) if (fd >= 0) ::close(fd);
  EXPECT_TRUE(serves_a_session(server.port()));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const long rss_after_kib = rss_kib(server.pid());
  std::cout << "flood: " << idle.size() << " idle + " << kSlowloris << " slowloris connections, " << idle_closed
            << " + " << slow_closed << " dropped within " << kTimeoutS + 2 << " s; /healthz first " << latencies_ms.front()
            << " ms, then worst "
            << worst_ms << " ms of " << latencies_ms.size() << " (ms:" << sequence << "); server RSS " << rss_before_kib << " -> "
            << rss_during_kib << " (peak) -> " << rss_after_kib << " KiB" << std::endl;
  EXPECT_LT(rss_during_kib - rss_before_kib, 200 * 1024) << "KiB for 10,000 idle connections";
}

}  // namespace
}  // namespace pdr::test
