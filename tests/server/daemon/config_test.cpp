// DaemonConfig: YAML < ANACALD_* environment < flags, and errors that name the key and its origin.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <algorithm>
#include <map>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/core/threads.h"
#include "daemon_config.h"

namespace anacal::server {
namespace {

namespace fs = std::filesystem;

struct Args {
  std::vector<std::string> items;
  std::vector<const char*> argv() const {
    std::vector<const char*> v = {"anacald"};
    for (const auto& s : items) v.push_back(s.c_str());
    return v;
  }
};

ParsedCommandLine parse(const std::vector<std::string>& args, const std::map<std::string, std::string>& env = {}) {
  Args a{args};
  const auto argv = a.argv();
  return parse_command_line(static_cast<int>(argv.size()), argv.data(),
                            [env](const std::string& name) -> std::optional<std::string> {
                              const auto it = env.find(name);
                              if (it == env.end()) return std::nullopt;
                              return it->second;
                            });
}

fs::path write_yaml(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / ("anacald_config_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

TEST(DaemonConfig, DefaultsFollowTheContract) {
  const auto r = parse({});
  ASSERT_TRUE(r.config) << r.output;
  const DaemonConfig& c = *r.config;
  EXPECT_EQ(c.listen, std::vector<std::string>{"127.0.0.1:50051"});
  EXPECT_EQ(c.threads, 0);
  EXPECT_EQ(c.max_queued, 64);
  EXPECT_EQ(c.max_pixels, 100'000'000);
  EXPECT_EQ(c.max_upload_bytes, 2LL << 30);
  EXPECT_EQ(c.max_spool_bytes, 8LL << 30);
  EXPECT_EQ(c.max_message_bytes, 8 << 20);
  EXPECT_DOUBLE_EQ(c.exit_timeout, 60);
  EXPECT_EQ(c.log_format, "plain");
  EXPECT_FALSE(c.allow_insecure_remote);
}

TEST(DaemonConfig, YamlThenEnvironmentThenFlags) {
  const fs::path yaml = write_yaml("layers.yaml",
                                   "threads: 3\nmax_queued: 5\nlisten: [127.0.0.1:7001, 'unix:/tmp/a.sock']\n"
                                   "exit_timeout: 2m\nallowed_roots: [/tmp]\nlog_level: debug\nmax_message_bytes: 16MiB\n");
  // YAML only.
  auto r = parse({"--config", yaml.string()});
  ASSERT_TRUE(r.config) << r.output;
  EXPECT_EQ(r.config->threads, 3);
  EXPECT_EQ(r.config->max_queued, 5);
  EXPECT_EQ(r.config->listen.size(), 2u);
  EXPECT_DOUBLE_EQ(r.config->exit_timeout, 120);
  EXPECT_EQ(r.config->allowed_roots, std::vector<std::string>{"/tmp"});
  EXPECT_EQ(r.config->max_message_bytes, 16 << 20);
  EXPECT_EQ(r.config->origin.at("threads").rfind("config " + yaml.string() + ":1", 0), 0u) << r.config->origin.at("threads");

  // The environment beats YAML, flags beat both; untouched keys keep the YAML value.
  r = parse({"--config", yaml.string(), "--threads", "2"},
            {{"ANACALD_THREADS", "4"}, {"ANACALD_MAX_QUEUED", "9"}, {"ANACALD_LISTEN", "127.0.0.1:0, unix:/tmp/b.sock"}});
  ASSERT_TRUE(r.config) << r.output;
  EXPECT_EQ(r.config->threads, 2);
  EXPECT_EQ(r.config->origin.at("threads"), "flag --threads");
  EXPECT_EQ(r.config->max_queued, 9);
  EXPECT_EQ(r.config->origin.at("max_queued"), "environment ANACALD_MAX_QUEUED");
  EXPECT_EQ(r.config->listen, (std::vector<std::string>{"127.0.0.1:0", "unix:/tmp/b.sock"}));
  EXPECT_EQ(r.config->log_level, "debug");

  // ANACALD_CONFIG selects the file when --config is absent.
  r = parse({}, {{"ANACALD_CONFIG", yaml.string()}});
  ASSERT_TRUE(r.config) << r.output;
  EXPECT_EQ(r.config->threads, 3);
}

TEST(DaemonConfig, RepeatableFlagsReplaceLowerLayers) {
  const auto r = parse({"--listen", "127.0.0.1:0", "--listen", "unix:/tmp/x.sock", "--set", "snr_min=10", "--set",
                        "fwhm=0.7", "--allow-insecure-remote"},
                       {{"ANACALD_LISTEN", "127.0.0.1:1"}});
  ASSERT_TRUE(r.config) << r.output;
  EXPECT_EQ(r.config->listen, (std::vector<std::string>{"127.0.0.1:0", "unix:/tmp/x.sock"}));
  EXPECT_EQ(r.config->set, (std::vector<std::string>{"snr_min=10", "fwhm=0.7"}));
  EXPECT_TRUE(r.config->allow_insecure_remote);
}

TEST(DaemonConfig, BadValuesNameTheKeyAndTheOrigin) {
  auto r = parse({"--threads", "many"});
  EXPECT_FALSE(r.config);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("threads (flag --threads)"), std::string::npos) << r.output;

  r = parse({}, {{"ANACALD_MAX_QUEUED", "-1"}});
  EXPECT_FALSE(r.config);
  EXPECT_NE(r.output.find("max_queued (environment ANACALD_MAX_QUEUED)"), std::string::npos) << r.output;

  const fs::path yaml = write_yaml("bad.yaml", "threads: 2\nlisten_port: 5\n");
  r = parse({"--config", yaml.string()});
  EXPECT_FALSE(r.config);
  EXPECT_NE(r.output.find("listen_port"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(yaml.string() + ":2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("unknown key"), std::string::npos) << r.output;

  r = parse({"--log-format", "xml"});
  EXPECT_NE(r.output.find("log_format"), std::string::npos) << r.output;
  r = parse({"--listen", "localhost"});
  EXPECT_NE(r.output.find("listen"), std::string::npos) << r.output;
  r = parse({"--max-message-bytes", "12XB"});
  EXPECT_NE(r.output.find("max_message_bytes"), std::string::npos) << r.output;
  r = parse({"--tls-cert", "/tmp/c.pem"});
  EXPECT_NE(r.output.find("tls_key"), std::string::npos) << r.output;
  r = parse({"--tls-client-ca", "/tmp/ca.pem"});
  EXPECT_NE(r.output.find("tls_client_ca"), std::string::npos) << r.output;
  r = parse({"--config", "/nonexistent/anacald.yaml"});
  EXPECT_FALSE(r.config);
  EXPECT_NE(r.output.find("/nonexistent/anacald.yaml"), std::string::npos) << r.output;
  r = parse({"--no-such-flag"});
  EXPECT_FALSE(r.config);
  EXPECT_EQ(r.exit_code, 2);
}

// Protects: `--threads 3000` on 2 CPUs started ~3000 worker threads and cut max_request_bytes to
// a sliver; `--threads 100000` starved the machine. Above 4 x the usable CPUs is a usage error
// (exit 2) naming the value and the cap, from every layer.
TEST(DaemonConfig, ThreadsAreCappedAtFourTimesTheUsableCpus) {
  const int cap = 4 * core::available_cpus();
  EXPECT_EQ(max_threads(), cap);
  auto r = parse({"--threads", std::to_string(cap)});
  ASSERT_TRUE(r.config) << r.output;
  EXPECT_EQ(r.config->threads, cap);
  for (const std::string& too_many : std::vector<std::string>{std::to_string(cap + 1), "3000", "100000"}) {
    r = parse({"--threads", too_many});
    EXPECT_FALSE(r.config) << too_many;
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.output.find("threads (flag --threads): " + too_many + " is above the cap of " + std::to_string(cap)),
              std::string::npos)
        << r.output;
  }
  r = parse({}, {{"ANACALD_THREADS", "100000"}});
  EXPECT_FALSE(r.config);
  EXPECT_NE(r.output.find("threads (environment ANACALD_THREADS): 100000 is above the cap"), std::string::npos) << r.output;
  const fs::path yaml = write_yaml("threads.yaml", "threads: 100000\n");
  r = parse({"--config", yaml.string()});
  EXPECT_FALSE(r.config);
  EXPECT_NE(r.output.find("threads (config " + yaml.string() + ":1): 100000 is above the cap"), std::string::npos)
      << r.output;
}

// The per-client spool quota: half the spool by default (at least one largest upload), checked
// against the other spool limits, and in the limits the services see.
TEST(DaemonConfig, SpoolBytesPerClient) {
  auto r = parse({});
  ASSERT_TRUE(r.config) << r.output;
  EXPECT_EQ(r.config->max_spool_bytes_per_client, 0);
  EXPECT_EQ(r.config->limits().max_spool_bytes_per_client, 4LL << 30);
  r = parse({"--max-spool-bytes", "3GiB"});
  ASSERT_TRUE(r.config) << r.output;
  EXPECT_EQ(r.config->limits().max_spool_bytes_per_client, 2LL << 30);  // max_upload_bytes
  r = parse({"--max-spool-bytes-per-client", "3GiB"}, {{"ANACALD_MAX_SPOOL_BYTES", "6GiB"}});
  ASSERT_TRUE(r.config) << r.output;
  EXPECT_EQ(r.config->limits().max_spool_bytes_per_client, 3LL << 30);
  r = parse({"--max-spool-bytes-per-client", "1GiB"});  // below max_upload_bytes
  EXPECT_FALSE(r.config);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("max_spool_bytes_per_client (flag --max-spool-bytes-per-client)"), std::string::npos) << r.output;
  r = parse({}, {{"ANACALD_MAX_SPOOL_BYTES_PER_CLIENT", "9GiB"}});  // above max_spool_bytes
  EXPECT_FALSE(r.config);
  EXPECT_NE(r.output.find("max_spool_bytes_per_client (environment"), std::string::npos) << r.output;
}

TEST(DaemonConfig, HelpAndVersionExitZero) {
  auto r = parse({"--version"});
  EXPECT_FALSE(r.config);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("anacald "), std::string::npos);
  EXPECT_NE(r.output.find("grpc"), std::string::npos);
  r = parse({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--allowed-root"), std::string::npos);
  EXPECT_NE(r.output.find("--exit-timeout"), std::string::npos);
}

TEST(DaemonConfig, DumpAndShaIdentifyTheValues) {
  const auto a = parse({"--threads", "2"});
  const auto b = parse({}, {{"ANACALD_THREADS", "2"}});
  const auto c = parse({"--threads", "3"});
  ASSERT_TRUE(a.config && b.config && c.config);
  EXPECT_EQ(config_sha256(*a.config), config_sha256(*b.config));  // same values, other origin
  EXPECT_NE(config_sha256(*a.config), config_sha256(*c.config));
  EXPECT_EQ(config_sha256(*a.config).size(), 64u);
  const std::string dump = dump_yaml(*a.config, true);
  EXPECT_NE(dump.find("threads: 2  # flag --threads"), std::string::npos) << dump;
}

TEST(ListenAddress, LoopbackAndUnix) {
  EXPECT_TRUE(parse_listen_address("127.0.0.1:0").loopback());
  EXPECT_TRUE(parse_listen_address("localhost:50051").loopback());
  EXPECT_TRUE(parse_listen_address("[::1]:50051").loopback());
  EXPECT_TRUE(parse_listen_address("unix:/tmp/a.sock").loopback());
  EXPECT_EQ(parse_listen_address("unix:/tmp/a.sock").path, "/tmp/a.sock");
  EXPECT_FALSE(parse_listen_address("0.0.0.0:50051").loopback());
  EXPECT_FALSE(parse_listen_address("[::]:50051").loopback());
  EXPECT_EQ(parse_listen_address("10.0.0.2:123").port, 123);
  EXPECT_THROW(parse_listen_address("10.0.0.2:70000"), core::Error);
  EXPECT_THROW(parse_listen_address("10.0.0.2"), core::Error);
  EXPECT_THROW(parse_listen_address("unix:"), core::Error);
}

}  // namespace
}  // namespace anacal::server

namespace anacal::server {
namespace {

// The boolean keys, as the dump writes them (a bare true/false; strings are quoted).
std::map<std::string, std::string> boolean_values(const DaemonConfig& c) {
  std::map<std::string, std::string> out;
  std::istringstream dump(dump_yaml(c));
  for (std::string line; std::getline(dump, line);) {
    const auto colon = line.find(": ");
    if (colon == std::string::npos) continue;
    const std::string value = line.substr(colon + 2);
    if (value == "true" || value == "false") out[line.substr(0, colon)] = value;
  }
  return out;
}

// Protects: every boolean flag binds its own variable. Before, all were bound to one shared bool,
// so two boolean flags on one command line both took the value of the last one given.
TEST(DaemonConfig, BooleanFlagsGivenTogetherEachTakeTheirOwnValue) {
  const auto defaults = parse({});
  ASSERT_TRUE(defaults.config) << defaults.output;
  const auto keys = boolean_values(*defaults.config);
  ASSERT_FALSE(keys.empty());
  for (int first : {0, 1}) {  // each flag the opposite of the one before it, both ways round
    std::vector<std::string> args;
    std::map<std::string, std::string> expected;
    int i = first;
    for (const auto& [key, value] : keys) {
      std::string flag = "--" + key;
      std::replace(flag.begin() + 2, flag.end(), '_', '-');
      expected[key] = i++ % 2 ? "true" : "false";
      args.push_back(flag + "=" + expected[key]);
    }
    const auto r = parse(args);
    ASSERT_TRUE(r.config) << r.output;
    EXPECT_EQ(boolean_values(*r.config), expected);
  }
}

}  // namespace
}  // namespace anacal::server
