#include "net/corked_stream.h"

#include <boost/asio/write.hpp>

namespace pdr::server {

void CorkedStream::start_send(bool even_corked) {
  if (sending_ || (corked_ && !even_corked) || pending_.empty() || failed_) return;
  // The send holds the connection alive, as a Beast operation's handler would; without an
  // owner (it is being destroyed) nothing can be sent any more.
  std::shared_ptr<void> owner = owner_.lock();
  if (!owner) return;
  sending_ = true;
  in_flight_.swap(pending_);  // both keep their capacity: no allocation per send
  pending_.clear();
  boost::asio::async_write(next_, boost::asio::buffer(in_flight_),
                           [this, owner = std::move(owner)](error_code ec, std::size_t) { on_sent(ec); });
}

void CorkedStream::on_sent(error_code ec) {
  sending_ = false;
  in_flight_.clear();
  if (ec) failed_ = ec;
  // A held write's bytes are already in pending_: it completes now, they go in the next send.
  if (held_write_) std::exchange(held_write_, nullptr)->complete(*this, failed_);
  start_send(pending_.size() > kMaxBufferedBytes);
  if (flushed_ && (failed_ || (!sending_ && pending_.empty()))) {
    std::exchange(flushed_, nullptr)->complete(*this, failed_);
  }
}

}  // namespace pdr::server
