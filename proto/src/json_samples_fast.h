// Internal to pdr::proto: the two decoders behind decode_client_text(), apart so that tests and
// benchmarks can run each one alone. decode_client_text() tries the fast one first and falls
// back to the DOM one for everything the fast one declines.
#pragma once

#include <optional>
#include <string_view>

#include "pdr/proto/stream_messages.h"

namespace pdr::proto::detail {

/// A `samples` message (docs/protocol.md, "samples (JSON encoding)") read in one pass without a
/// DOM, or nullopt for anything else: another type, a key other than type/seq/samples, a key
/// twice, an escape or a non-ASCII byte in a string, any error, samples beyond `limits`.
/// It returns a batch only where decode_client_text_dom() returns the same batch bit for bit.
std::optional<SampleBatch> decode_samples_fast(std::string_view text, const DecodeLimits& limits);

/// The nlohmann-json decoder of every device text frame: the reference for every result and
/// every error code and message.
Result<ClientMessage> decode_client_text_dom(std::string_view text, const DecodeLimits& limits);

}  // namespace pdr::proto::detail
