// SHA-256 (FIPS 180-4), for storing tokens as hashes. Small and dependency-free; checked
// against the NIST test vectors in tests/unit/storage/storage_sha256_test.cpp.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace pdr::storage {

using Sha256Digest = std::array<std::uint8_t, 32>;

Sha256Digest sha256(std::string_view data);
/// 64 lowercase hex characters.
std::string sha256_hex(std::string_view data);

}  // namespace pdr::storage
