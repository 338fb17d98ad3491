// What the kernel charges for the work every streamed frame needs, on this machine: the floor
// under pdr-server + pdr-loadgen. A frame costs at least one loopback message in
// (the samples) and one out (poses and ack, coalesced), each seen by a process that may be
// asleep in epoll, so a wakeup of the other side too.
//   build/release/tests/bench/pdr_bench --benchmark_filter=BM_Kernel --benchmark_repetitions=5
// BM_KernelSyscall is the cheapest system call, the baseline: a VM that traps system calls
// shows here first. One iteration is one message (or one call).
#include <benchmark/benchmark.h>

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <array>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace {

// A connected loopback TCP pair with TCP_NODELAY, as pdr-server and its devices use.
struct LoopbackPair {
  int client = -1;
  int server = -1;
  LoopbackPair() {
    const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof address;
    if (listener < 0 || ::bind(listener, reinterpret_cast<sockaddr*>(&address), length) != 0 ||
        ::getsockname(listener, reinterpret_cast<sockaddr*>(&address), &length) != 0 ||
        ::listen(listener, 1) != 0) {
      throw std::runtime_error("loopback listener");
    }
    client = ::socket(AF_INET, SOCK_STREAM, 0);
    if (::connect(client, reinterpret_cast<sockaddr*>(&address), length) != 0) {
      throw std::runtime_error("loopback connect");
    }
    server = ::accept(listener, nullptr, nullptr);
    ::close(listener);
    const int one = 1;
    ::setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    ::setsockopt(server, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  ~LoopbackPair() {
    ::close(client);
    ::close(server);
  }
  LoopbackPair(const LoopbackPair&) = delete;
  LoopbackPair& operator=(const LoopbackPair&) = delete;
};

// A binary frame of 10 samples is 16 + 10 x 56 bytes; a pose message about as long.
constexpr std::size_t kMessageBytes = 576;

// Reads exactly `bytes` (TCP may split a message).
void read_exactly(int fd, char* buffer, std::size_t bytes) {
  std::size_t got = 0;
  while (got < bytes) {
    const ssize_t n = ::recv(fd, buffer + got, bytes - got, 0);
    if (n <= 0) throw std::runtime_error("loopback recv");
    got += static_cast<std::size_t>(n);
  }
}

void BM_KernelSyscall(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(::syscall(SYS_getppid));
}
BENCHMARK(BM_KernelSyscall);

// One message sent and read back by the same thread: the TCP path, no wakeup.
void BM_KernelLoopbackMessage(benchmark::State& state) {
  LoopbackPair pair;
  std::array<char, kMessageBytes> out{};
  std::array<char, kMessageBytes> in{};
  for (auto _ : state) {
    if (::send(pair.client, out.data(), out.size(), 0) != static_cast<ssize_t>(out.size())) {
      state.SkipWithError("send");
      break;
    }
    read_exactly(pair.server, in.data(), in.size());
  }
}
BENCHMARK(BM_KernelLoopbackMessage);

// A request and its reply between two threads that block in recv: two messages and two
// wakeups per iteration, what one frame and its poses cost the pair of processes at best.
void BM_KernelLoopbackRoundTrip(benchmark::State& state) {
  LoopbackPair pair;
  std::thread echo([&pair] {
    std::array<char, kMessageBytes> buffer{};
    try {
      for (;;) {
        read_exactly(pair.server, buffer.data(), buffer.size());
        if (buffer[0] == 'q') return;
        ::send(pair.server, buffer.data(), buffer.size(), 0);
      }
    } catch (const std::exception&) {
    }
  });
  std::array<char, kMessageBytes> message{};
  for (auto _ : state) {
    ::send(pair.client, message.data(), message.size(), 0);
    read_exactly(pair.client, message.data(), message.size());
  }
  message[0] = 'q';
  ::send(pair.client, message.data(), message.size(), 0);
  echo.join();
}
BENCHMARK(BM_KernelLoopbackRoundTrip)->UseRealTime();

}  // namespace
