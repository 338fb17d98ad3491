#include "server.h"

#include <algorithm>
#include <csignal>
#include <iostream>
#include <thread>
#include <vector>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/signal_set.hpp>

#include "log.h"
#include "net/http_session.h"
#include "stream/storage_session_store.h"
#include "server_context.h"
#include "stream/session.h"
#include "stream/sensor_logger_push.h"
#include "stream/session_registry.h"

namespace pdr::server {

namespace {

constexpr auto kTickPeriod = std::chrono::seconds(1);
constexpr auto kStopPollPeriod = std::chrono::milliseconds(20);
constexpr auto kAcceptRetryDelay = std::chrono::milliseconds(100);
constexpr auto kRetentionPeriod = std::chrono::hours(1);

// After a crash, sessions still marked active were streaming: they become interrupted (a
// device may resume them; a resume makes them active again).
void mark_interrupted(storage::Store& database) {
  storage::SessionFilter filter;
  filter.status = storage::SessionStatus::active;
  filter.limit = 1000;
  std::vector<std::string> ids;
  for (;;) {
    storage::SessionPage page = database.list_sessions(filter);
    for (const auto& session : page.sessions) ids.push_back(session.id);
    if (page.next_cursor.empty()) break;
    filter.cursor = page.next_cursor;
  }
  for (const std::string& id : ids) {
    storage::SessionUpdate update;
    update.status = storage::SessionStatus::interrupted;
    while (storage::errc_of(database.update_session(id, update, {})) == storage::Errc::queue_full) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  database.flush();
}

tcp::endpoint resolve_listen(asio::io_context& io, const ServerConfig& config) {
  error_code ec;
  const asio::ip::address address = asio::ip::make_address(config.listen_address, ec);
  if (!ec) return {address, config.listen_port};
  tcp::resolver resolver(io);  // a host name such as "localhost"
  const auto results = resolver.resolve(config.listen_address, std::to_string(config.listen_port), ec);
  if (ec || results.empty()) throw ConfigError("cannot resolve listen address \"" + config.listen_address + "\"");
  return results.begin()->endpoint();
}

std::vector<std::unique_ptr<PoolContext>> make_io_pool(int threads) {
  std::vector<std::unique_ptr<PoolContext>> pool;
  for (int i = 0; i < std::max(threads, 1); ++i) pool.push_back(std::make_unique<PoolContext>());
  return pool;
}

}  // namespace

// Member order matters for destruction: sessions (registry) go before the io_context their
// timers belong to; metrics and the context outlive the io_context, whose destruction destroys
// the connections still held by its handlers.
struct Server::Impl {
  Impl(ServerConfig server_config, std::shared_ptr<storage::Store> db)
      : config(std::move(server_config)),
        database(std::move(db)),
        store(database ? std::shared_ptr<SessionStore>(std::make_shared<StorageSessionStore>(database))
                       : std::make_shared<InMemorySessionStore>()),
        auth(config, database.get()),
        blocking_pool(static_cast<std::size_t>(config.rest_threads)),
        io_pool(make_io_pool(config.threads)),
        io(*io_pool.front()),
        context{io, io_pool, config, metrics, *store, registry, connections, auth, database.get(), blocking_pool} {
    context.pushes = &pushes;
  }
  ~Impl() {
    blocking_pool.join();
    for (const auto& pool_io : io_pool) pool_io->shut_down();  // see PoolContext
  }

  ServerConfig config;
  std::shared_ptr<storage::Store> database;
  std::shared_ptr<SessionStore> store;
  Authenticator auth;
  asio::thread_pool blocking_pool;
  Metrics metrics;
  ConnectionSet connections;
  std::vector<std::unique_ptr<PoolContext>> io_pool;  ///< one per thread; [0] is the control one
  asio::io_context& io;
  SessionRegistry registry;
  ServerContext context;
  PushRegistry pushes{context};
  Strand control{asio::make_strand(io)};
  tcp::acceptor acceptor{control};
  asio::signal_set signals{control};
  asio::steady_timer tick_timer{control};
  asio::steady_timer accept_retry_timer{control};
  asio::steady_timer stop_timer{control};
  asio::steady_timer retention_timer{control};
  std::chrono::steady_clock::time_point stop_deadline;

  void do_accept();
  void on_accept(error_code ec, tcp::socket socket);
  void tick();
  void schedule_retention(std::chrono::seconds delay);
  void begin_stop();
  void poll_stop();
};

void Server::Impl::do_accept() {
  acceptor.async_accept(asio::make_strand(context.next_io()), [this](error_code ec, tcp::socket socket) {
    on_accept(ec, std::move(socket));
  });
}

void Server::Impl::on_accept(error_code ec, tcp::socket socket) {
  if (context.stopping || !acceptor.is_open()) return;
  if (ec) {
    // Out of file descriptors and the like: wait a little instead of spinning on accept.
    accept_retry_timer.expires_after(kAcceptRetryDelay);
    accept_retry_timer.async_wait([this](error_code timer_ec) {
      if (!timer_ec && !context.stopping) do_accept();
    });
    return;
  }
  error_code ignored;
  socket.set_option(tcp::no_delay(true), ignored);  // small messages: latency over batching
  std::make_shared<HttpSession>(std::move(socket), context)->run();
  do_accept();
}

void Server::Impl::tick() {
  tick_timer.expires_after(kTickPeriod);
  tick_timer.async_wait([this](error_code ec) {
    if (ec) return;
    metrics.tick(std::chrono::steady_clock::now());
    if (database) {
      const std::int64_t queued = database->stats().queued_records;
      if (queued > context.storage_queue_peak) context.storage_queue_peak = queued;
    }
    tick();
  });
}

// Retention runs on the blocking pool (it deletes in small transactions), hourly.
void Server::Impl::schedule_retention(std::chrono::seconds delay) {
  if (!database || (config.retention_days == 0 && config.retention_raw_days == 0)) return;
  retention_timer.expires_after(delay);
  retention_timer.async_wait([this](error_code ec) {
    if (ec || context.stopping) return;
    asio::post(blocking_pool, [this] {
      storage::RetentionPolicy policy;
      if (config.retention_days > 0) policy.session_max_age_days = config.retention_days;
      if (config.retention_raw_days > 0) policy.raw_max_age_days = config.retention_raw_days;
      try {
        const storage::RetentionReport report = database->apply_retention(policy, unix_now_us());
        if (report.sessions_deleted + report.sessions_raw_purged > 0) {
          log::info("retention")
              .field("sessions_deleted", report.sessions_deleted)
              .field("sessions_raw_purged", report.sessions_raw_purged);
        }
      } catch (const std::exception& e) {
        log::error("retention_failed").field("error", e.what());
      }
    });
    schedule_retention(kRetentionPeriod);
  });
}

void Server::Impl::begin_stop() {
  if (context.stopping.exchange(true)) return;
  error_code ignored;
  acceptor.close(ignored);
  signals.cancel(ignored);
  accept_retry_timer.cancel();
  retention_timer.cancel();
  pushes.shutdown();
  for (const auto& session : registry.snapshot()) session->shutdown();
  connections.shutdown_all();
  stop_deadline = std::chrono::steady_clock::now() + to_duration(config.shutdown_grace_s);
  poll_stop();
}

// Stops the io_context once every session and WebSocket is closed, or at the grace deadline.
void Server::Impl::poll_stop() {
  const bool drained = registry.size() == 0 && connections.size() == 0;
  if (drained || std::chrono::steady_clock::now() >= stop_deadline) {
    tick_timer.cancel();
    for (const auto& pool_io : io_pool) pool_io->stop();  // also ends idle keep-alive HTTP connections
    return;
  }
  stop_timer.expires_after(kStopPollPeriod);
  stop_timer.async_wait([this](error_code ec) {
    if (!ec) poll_stop();
  });
}

Server::Server(ServerConfig config, std::shared_ptr<storage::Store> database)
    : impl_(std::make_unique<Impl>(std::move(config), std::move(database))) {
  if (impl_->database && impl_->database->stats().writable) mark_interrupted(*impl_->database);
}

Server::~Server() = default;

std::uint16_t Server::start(bool handle_signals) {
  if (handle_signals) {
    // Before the port is announced: a SIGTERM right after "listening on" must stop gracefully,
    // not kill the process with the default action.
    impl_->signals.add(SIGINT);
    impl_->signals.add(SIGTERM);
    impl_->signals.async_wait([this](error_code ec, int) {
      if (!ec) request_stop();
    });
  }
  const tcp::endpoint endpoint = resolve_listen(impl_->io, impl_->config);
  tcp::acceptor& acceptor = impl_->acceptor;
  acceptor.open(endpoint.protocol());
  acceptor.set_option(asio::socket_base::reuse_address(true));
  acceptor.bind(endpoint);
  acceptor.listen(asio::socket_base::max_listen_connections);
  return acceptor.local_endpoint().port();
}

std::string Server::local_endpoint() const {
  const tcp::endpoint endpoint = impl_->acceptor.local_endpoint();
  const std::string address = endpoint.address().to_string();
  return (endpoint.address().is_v6() ? "[" + address + "]" : address) + ":" + std::to_string(endpoint.port());
}

void Server::run() {
  Impl& impl = *impl_;
  asio::post(impl.control, [&impl] {
    impl.do_accept();
    impl.tick();
    impl.schedule_retention(std::chrono::seconds(1));
  });
  // The other contexts have no work until a connection comes: guards keep them running until
  // poll_stop() stops every context.
  std::vector<asio::executor_work_guard<asio::io_context::executor_type>> guards;
  std::vector<std::thread> threads;
  for (std::size_t i = 1; i < impl.io_pool.size(); ++i) {
    PoolContext& pool_io = *impl.io_pool[i];
    guards.push_back(asio::make_work_guard(pool_io));
    threads.emplace_back([&pool_io] { pool_io.run(); });
  }
  impl.io.run();
  for (auto& guard : guards) guard.reset();
  for (std::thread& thread : threads) thread.join();
}

void Server::request_stop() {
  asio::post(impl_->control, [impl = impl_.get()] { impl->begin_stop(); });
}

const Metrics& Server::metrics() const { return impl_->metrics; }

}  // namespace pdr::server
