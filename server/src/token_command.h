// `pdr-server token ...`: token management on a data directory, without a running server.
//   token create --scope ingest|read|admin [--device ID] [--label TEXT] --data-dir DIR
//       prints the secret alone on stdout (scripts: TOKEN=$(pdr-server token create ...))
//   token list --data-dir DIR           one line per token: id scope device label created
//   token revoke ID --data-dir DIR
// --data-dir falls back to PDR_DATA_DIR.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "config.h"

namespace pdr::server {

/// Returns the exit code: 0 done, 1 storage failure (message on err), 2 usage error.
int run_token_command(const std::vector<std::string>& args, const EnvLookup& env, std::ostream& out,
                      std::ostream& err);

}  // namespace pdr::server
