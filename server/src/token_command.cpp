#include "token_command.h"

#include <map>
#include <ostream>

#include "rest/time_text.h"
#include "pdr/storage/sqlite_store.h"

namespace pdr::server {

namespace {

constexpr std::string_view kUsage =
    "usage: pdr-server token create --scope ingest|read|admin [--device ID] [--label TEXT] --data-dir DIR\n"
    "       pdr-server token list --data-dir DIR\n"
    "       pdr-server token revoke ID --data-dir DIR\n";

struct Parsed {
  std::string verb;
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;
};

Parsed parse(const std::vector<std::string>& args) {
  Parsed parsed;
  if (args.empty()) throw ConfigError("missing sub-command (create, list, revoke)");
  parsed.verb = args.front();
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg.rfind("--", 0) != 0) {
      parsed.positional.push_back(arg);
      continue;
    }
    const auto equals = arg.find('=');
    const std::string name = arg.substr(2, equals == std::string::npos ? std::string::npos : equals - 2);
    if (name != "scope" && name != "device" && name != "label" && name != "data-dir") {
      throw ConfigError("unknown option --" + name);
    }
    if (equals != std::string::npos) {
      parsed.options[name] = arg.substr(equals + 1);
    } else if (i + 1 < args.size()) {
      parsed.options[name] = args[++i];
    } else {
      throw ConfigError("option --" + name + " needs a value");
    }
  }
  return parsed;
}

int create(const Parsed& p, storage::Store& store, std::ostream& out, std::ostream& err) {
  const auto scope_it = p.options.find("scope");
  if (scope_it == p.options.end()) throw ConfigError("token create needs --scope ingest|read|admin");
  const auto scope = storage::token_scope_from_string(scope_it->second);
  if (!scope) throw ConfigError("--scope must be ingest, read or admin, got \"" + scope_it->second + "\"");
  storage::NewToken token;
  token.scope = *scope;
  if (const auto it = p.options.find("device"); it != p.options.end()) {
    if (*scope != storage::TokenScope::ingest) throw ConfigError("--device applies to ingest tokens only");
    token.device_id = it->second;
  }
  if (const auto it = p.options.find("label"); it != p.options.end()) token.label = it->second;
  const storage::CreatedToken created = store.create_token(token);
  out << created.secret << std::endl;
  err << "pdr-server: created " << storage::to_string(created.info.scope) << " token " << created.info.id
      << (token.device_id ? " for device " + *token.device_id : std::string()) << '\n';
  return 0;
}

}  // namespace

int run_token_command(const std::vector<std::string>& args, const EnvLookup& env, std::ostream& out,
                      std::ostream& err) {
  Parsed parsed;
  std::string data_dir;
  try {
    parsed = parse(args);
    if (const auto it = parsed.options.find("data-dir"); it != parsed.options.end()) data_dir = it->second;
    else if (const auto from_env = env("PDR_DATA_DIR")) data_dir = *from_env;
    if (data_dir.empty()) throw ConfigError("--data-dir DIR (or PDR_DATA_DIR) is required");
    if (parsed.verb != "create" && parsed.verb != "list" && parsed.verb != "revoke") {
      throw ConfigError("unknown sub-command \"" + parsed.verb + "\"");
    }
    if ((parsed.verb == "revoke") != (parsed.positional.size() == 1) || parsed.positional.size() > 1) {
      throw ConfigError(parsed.verb == "revoke" ? "token revoke needs one token id" : "unexpected argument");
    }
  } catch (const ConfigError& e) {
    err << "pdr-server token: " << e.what() << '\n' << kUsage;
    return 2;
  }
  try {
    const auto store = storage::open_sqlite_store(data_dir);
    if (parsed.verb == "create") return create(parsed, *store, out, err);
    if (parsed.verb == "list") {
      for (const storage::TokenInfo& t : store->list_tokens()) {
        out << t.id << ' ' << storage::to_string(t.scope) << ' ' << t.device_id.value_or("-") << ' '
            << (t.label.empty() ? "-" : t.label) << ' ' << format_time_iso(t.created_unix_us)
            << (t.revoked_unix_us ? " revoked" : "") << '\n';
      }
      return 0;
    }
    if (!store->revoke_token(parsed.positional.front())) {
      err << "pdr-server token: no live token with id " << parsed.positional.front() << '\n';
      return 1;
    }
    return 0;
  } catch (const ConfigError& e) {
    err << "pdr-server token: " << e.what() << '\n' << kUsage;
    return 2;
  } catch (const std::exception& e) {
    err << "pdr-server token: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace pdr::server
