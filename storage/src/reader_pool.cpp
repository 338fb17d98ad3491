#include "reader.h"

namespace pdr::storage::detail {

ReaderPool::ReaderPool(const Factory& open, std::int32_t connections) {
  for (std::int32_t i = 0; i < connections; ++i) idle_.push_back(open());
}

ReaderPool::Lease ReaderPool::lease() {
  std::unique_lock lock(mutex_);
  available_.wait(lock, [&] { return !idle_.empty(); });
  std::unique_ptr<ReadConnection> connection = std::move(idle_.back());
  idle_.pop_back();
  return Lease(*this, std::move(connection));
}

void ReaderPool::give_back(std::unique_ptr<ReadConnection> connection) {
  {
    std::lock_guard lock(mutex_);
    idle_.push_back(std::move(connection));
  }
  available_.notify_one();
}

}  // namespace pdr::storage::detail
