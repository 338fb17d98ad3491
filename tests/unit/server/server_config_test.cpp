// pdr-server configuration: flags, environment, config file, precedence and errors.
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>
#include <vector>

#include "options.h"
#include "pdr/server/config.h"
#include "pdr/server/http_target.h"

namespace pdr::server {
namespace {

struct Sources {
  std::map<std::string, std::string> env;
  std::map<std::string, std::string> files;

  ServerConfig load(const std::vector<std::string>& args) const {
    return load_config(
        args,
        [this](const std::string& name) -> std::optional<std::string> {
          const auto it = env.find(name);
          if (it == env.end()) return std::nullopt;
          return it->second;
        },
        [this](const std::string& path) {
          const auto it = files.find(path);
          if (it == files.end()) throw ConfigError("cannot read config file " + path);
          return it->second;
        });
  }
};

TEST(ServerConfig, DefaultsWithoutAnySource) {
  const ServerConfig config = Sources{}.load({});
  EXPECT_EQ(config.listen_address, "127.0.0.1");
  EXPECT_EQ(config.listen_port, 8080);
  EXPECT_EQ(config.output_rate_hz, 10.0);
  EXPECT_TRUE(config.token.empty());
  EXPECT_FALSE(config.help);
}

TEST(ServerConfig, FlagsInBothSpellings) {
  const ServerConfig config = Sources{}.load({"--listen", "0.0.0.0:0", "--threads=4", "--token", "abc",
                                              "--max-samples-per-frame=50", "--idle-timeout-s", "2.5",
                                              "--output-rate-hz", "0", "--data-dir", "/tmp/x"});
  EXPECT_EQ(config.listen_address, "0.0.0.0");
  EXPECT_EQ(config.listen_port, 0);
  EXPECT_EQ(config.threads, 4);
  EXPECT_EQ(config.token, "abc");
  EXPECT_EQ(config.max_samples_per_frame, 50u);
  EXPECT_EQ(config.idle_timeout_s, 2.5);
  EXPECT_EQ(config.output_rate_hz, 0.0);
  EXPECT_EQ(config.data_dir, "/tmp/x");
  EXPECT_EQ(Sources{}.load({}).chunk_linger_ms, 200);
  EXPECT_EQ(Sources{}.load({"--chunk-linger-ms", "1000"}).chunk_linger_ms, 1000);
}

TEST(ServerConfig, Ipv6ListenAddressInBrackets) {
  const ServerConfig config = Sources{}.load({"--listen", "[::1]:9000"});
  EXPECT_EQ(config.listen_address, "::1");
  EXPECT_EQ(config.listen_port, 9000);
}

TEST(ServerConfig, PrecedenceIsFlagThenEnvironmentThenFileThenDefault) {
  Sources sources;
  sources.files["/etc/pdr.conf"] =
      "# comment\n\nmax-sessions = 11\nmax_frame_bytes=2048  # trailing comment\ntoken = from-file\n"
      "linger-s = 3\n";
  sources.env["PDR_CONFIG"] = "/etc/pdr.conf";
  sources.env["PDR_MAX_FRAME_BYTES"] = "4096";
  sources.env["PDR_TOKEN"] = "from-env";
  const ServerConfig config = sources.load({"--token", "from-flag"});
  EXPECT_EQ(config.max_sessions, 11u);        // file only
  EXPECT_EQ(config.max_frame_bytes, 4096u);   // env beats file
  EXPECT_EQ(config.token, "from-flag");       // flag beats env
  EXPECT_EQ(config.linger_s, 3.0);
  EXPECT_EQ(config.handshake_timeout_s, 10.0);  // default
}

TEST(ServerConfig, ConfigFlagBeatsConfigEnvironment) {
  Sources sources;
  sources.files["a.conf"] = "threads = 3\n";
  sources.files["b.conf"] = "threads = 5\n";
  sources.env["PDR_CONFIG"] = "a.conf";
  EXPECT_EQ(sources.load({"--config", "b.conf"}).threads, 5);
}

TEST(ServerConfig, HelpIsAFlagNotAnError) {
  EXPECT_TRUE(Sources{}.load({"--help"}).help);
  EXPECT_TRUE(Sources{}.load({"-h"}).help);
  EXPECT_NE(server_usage().find("--max-sessions"), std::string_view::npos);
  EXPECT_NE(server_usage().find("PDR_"), std::string_view::npos);
}

TEST(ServerOptions, EveryDefaultReadsBackThroughFlagEnvironmentAndFile) {
  const ServerConfig defaults;
  std::vector<std::string> args;
  Sources env;
  std::string file;
  for (const OptionSpec& option : server_options()) {
    const std::string value = option.show(defaults);
    args.push_back("--" + std::string(option.name) + "=" + value);
    if (option.name == "config") continue;  // names the file itself
    env.env[env_name(option.name)] = value;
    file += std::string(option.name) + " = " + value + "\n";
  }
  env.files["all.conf"] = file;
  const ServerConfig from_flags = Sources{}.load(args);
  const ServerConfig from_env = env.load({});
  const ServerConfig from_file = env.load({"--config", "all.conf"});
  for (const OptionSpec& option : server_options()) {
    EXPECT_EQ(option.show(from_flags), option.show(defaults)) << "--" << option.name;
    EXPECT_EQ(option.show(from_env), option.show(defaults)) << env_name(option.name);
    if (option.name != "config") {
      EXPECT_EQ(option.show(from_file), option.show(defaults)) << option.name;
    }
  }
}

TEST(ServerOptions, HelpAndMarkdownListEveryOptionOnce) {
  const std::string usage = server_usage();
  const std::string markdown = options_markdown();
  std::set<std::string> names;
  for (const OptionSpec& option : server_options()) {
    EXPECT_TRUE(names.insert(std::string(option.name)).second) << option.name << " declared twice";
    EXPECT_FALSE(option.help.empty()) << option.name;
    const std::string flag = "--" + std::string(option.name) + " ";
    EXPECT_NE(usage.find(flag), std::string::npos) << flag;
    // A switch has no metavar: its cell closes right after the name.
    const std::string cell = "`--" + std::string(option.name) + (option.metavar.empty() ? "`" : " ");
    EXPECT_NE(markdown.find(cell), std::string::npos) << cell;
    EXPECT_NE(markdown.find("`" + env_name(option.name) + "`"), std::string::npos) << option.name;
  }
  EXPECT_NE(usage.find("(default 127.0.0.1:8080)"), std::string::npos) << usage;
  EXPECT_NE(markdown.find("| `--storage sqlite\\|memory` | `PDR_STORAGE` | `sqlite` |"), std::string::npos)
      << markdown;
}

TEST(ServerConfig, ErrorsNameTheOptionAndTheSource) {
  const auto message = [](const Sources& sources, const std::vector<std::string>& args) {
    try {
      sources.load(args);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({}, {"--bogus", "1"}).find("--bogus"), std::string::npos);
  EXPECT_NE(message({}, {"--threads"}).find("needs a value"), std::string::npos);
  EXPECT_NE(message({}, {"--threads", "zero"}).find("--threads"), std::string::npos);
  EXPECT_NE(message({}, {"--threads", "0"}).find("1 .. 256"), std::string::npos);
  EXPECT_NE(message({}, {"--listen", "8080"}).find("ADDR:PORT"), std::string::npos);
  EXPECT_NE(message({}, {"--listen", "1.2.3.4:70000"}).find("--listen"), std::string::npos);
  EXPECT_NE(message({}, {"--idle-timeout-s", "nan"}).find("--idle-timeout-s"), std::string::npos);
  EXPECT_NE(message({}, {"--chunk-linger-ms", "-1"}).find("--chunk-linger-ms"), std::string::npos);
  EXPECT_NE(message({}, {"stray"}).find("unexpected argument"), std::string::npos);
  Sources env;
  env.env["PDR_MAX_SESSIONS"] = "-3";
  EXPECT_NE(message(env, {}).find("PDR_MAX_SESSIONS"), std::string::npos);
  Sources file;
  file.files["c"] = "threads = 2\nno equals sign\n";
  EXPECT_NE(message(file, {"--config", "c"}).find("c:2"), std::string::npos);
  file.files["d"] = "colour = blue\n";
  EXPECT_NE(message(file, {"--config", "d"}).find("unknown key"), std::string::npos);
  EXPECT_NE(message({}, {"--config", "missing.conf"}).find("missing.conf"), std::string::npos);
}

TEST(ServerConfig, TokenCheck) {
  ServerConfig none;  // no --token: it admits nothing (stored tokens or --no-auth decide)
  EXPECT_FALSE(token_accepted(none, "anything"));
  EXPECT_FALSE(token_accepted(none, ""));
  ServerConfig closed;
  closed.token = "s3cret";
  EXPECT_TRUE(token_accepted(closed, "s3cret"));
  EXPECT_FALSE(token_accepted(closed, "s3cre"));
  EXPECT_FALSE(token_accepted(closed, "s3cret!"));
  EXPECT_FALSE(token_accepted(closed, ""));
  EXPECT_FALSE(token_accepted(closed, "S3cret"));
}

TEST(ServerConfig, NoAuthIsASwitchAndOnlyForLoopback) {
  const auto load = [](const std::vector<std::string>& args) { return Sources{}.load(args); };
  const auto message = [](const Sources& sources, const std::vector<std::string>& args) {
    try {
      sources.load(args);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_TRUE(load({"--no-auth"}).no_auth);
  EXPECT_TRUE(load({"--no-auth", "--listen", "[::1]:9000"}).no_auth);
  EXPECT_FALSE(load({"--no-auth=false", "--listen", "0.0.0.0:9000"}).no_auth);
  EXPECT_FALSE(load({}).no_auth);
  // A server on a network never starts open, however it was asked: flag, variable or file.
  EXPECT_NE(message({}, {"--no-auth", "--listen", "0.0.0.0:9000"}).find("not a loopback"), std::string::npos);
  Sources env;
  env.env["PDR_NO_AUTH"] = "true";
  env.env["PDR_LISTEN"] = "192.168.1.4:8080";
  EXPECT_NE(message(env, {}).find("not a loopback"), std::string::npos);
  EXPECT_NE(message({}, {"--no-auth", "--listen", "127.0.0.1.evil:80"}).find("loopback"), std::string::npos);
  EXPECT_NE(message({}, {"--no-auth", "maybe"}).find("unexpected argument"), std::string::npos);
}

TEST(ServerConfig, LoopbackAddresses) {
  for (const char* yes : {"127.0.0.1", "127.8.0.1", "::1", "localhost"}) EXPECT_TRUE(is_loopback_address(yes)) << yes;
  for (const char* no : {"0.0.0.0", "::", "10.0.0.1", "127.0.0.1x", "1270.0.0.1", ""}) EXPECT_FALSE(is_loopback_address(no)) << no;
}

TEST(HttpTarget, PathQueryAndLiveRoute) {
  const Target target = parse_target("/v1/sessions/ab%20c/live?x=1&token=t%2Bk+n");
  EXPECT_EQ(target.path, "/v1/sessions/ab c/live");
  EXPECT_EQ(query_value(target.query, "token"), "t+k n");
  EXPECT_EQ(query_value(target.query, "x"), "1");
  EXPECT_FALSE(query_value(target.query, "y").has_value());
  EXPECT_EQ(live_session_id("/v1/sessions/0123abcd/live"), "0123abcd");
  EXPECT_FALSE(live_session_id("/v1/sessions//live").has_value());
  EXPECT_FALSE(live_session_id("/v1/sessions/a/b/live").has_value());
  EXPECT_FALSE(live_session_id("/v1/sessions/a/trajectory").has_value());
  EXPECT_EQ(bearer_token("Bearer abc"), "abc");
  EXPECT_EQ(bearer_token("bearer abc"), "abc");
  EXPECT_FALSE(bearer_token("Basic abc").has_value());
  EXPECT_EQ(parse_target("/healthz%").path, "/healthz%");  // a broken escape stays as it is
}

}  // namespace
}  // namespace pdr::server
