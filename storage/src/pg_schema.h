// Versioned PostgreSQL schema. schema_migrations is the authority (highest version applied);
// migrations only ever append. Tables mirror the SQLite schema (schema.cpp) column for
// column, so a session's rows move between backends unchanged.
#pragma once

#include <cstdint>

#include "pg.h"

namespace pdr::storage::detail::pg {

std::int32_t latest_schema_version();

/// Applies every pending migration in one transaction under an advisory lock, so nodes that
/// start together apply each step once. Throws StorageError: schema_too_new if the database
/// is newer than this build.
void migrate(Connection& connection);

}  // namespace pdr::storage::detail::pg
