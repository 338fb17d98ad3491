// Helpers for tests on a real SqliteStore in a TempDir: wait for one queued write's commit,
// and a plain session. Header-only, so pdr_test_support does not depend on pdr::storage; the
// tests that include it link pdr::storage themselves.
#pragma once

#include <future>
#include <string>
#include <system_error>

#include "pdr/storage/records.h"
#include "pdr/storage/store.h"

namespace pdr::test {

/// Calls `queue(callback)` (one queued write) and waits for the callback: the write's commit
/// result, or the refusal `queue` returned (then no callback runs).
template <typename Queue>
std::error_code committed(Queue&& queue) {
  std::promise<std::error_code> done;
  auto result = done.get_future();
  if (const std::error_code refused = queue([&](std::error_code ec) { done.set_value(ec); }))
    return refused;
  return result.get();
}

/// A foot session at 100 Hz on device "dev", estimator "ekf", default settings.
inline storage::NewSession plain_session(const std::string& id) {
  storage::NewSession s;
  s.id = id;
  s.device_id = "dev";
  s.started_unix_us = 1'700'000'000'000'000;
  s.sample_rate_hz = 100.0;
  s.placement = "foot";
  s.estimator_mode = "ekf";
  return s;
}

}  // namespace pdr::test
