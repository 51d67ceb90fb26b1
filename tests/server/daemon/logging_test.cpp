// --log-format json: every line is one valid JSON object in valid UTF-8, whatever bytes the
// message carries (file names, FITS header bytes, a client's text).
#include <gtest/gtest.h>
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "logging.h"

namespace anacal::server {
namespace {

namespace fs = std::filesystem;

// Strict: nlohmann's parser refuses invalid UTF-8 and raw control characters in strings.
std::string parsed_string(const std::string& quoted) { return nlohmann::json::parse(quoted).get<std::string>(); }

// Protects: raw non-UTF-8 bytes went into JSON lines as they were (4 of 30 lines of a tester's
// log were invalid JSON). Invalid bytes become U+FFFD; valid UTF-8 passes unchanged.
TEST(JsonQuote, InvalidUtf8BecomesTheReplacementCharacter) {
  EXPECT_EQ(parsed_string(json_quote("caf\xc3\xa9 \xe2\x9c\x93")), "caf\xc3\xa9 \xe2\x9c\x93");
  EXPECT_EQ(parsed_string(json_quote("OBJECT='M\xe9sier'")), "OBJECT='M\xef\xbf\xbdsier'");  // Latin-1 byte
  EXPECT_EQ(parsed_string(json_quote("\xff\xfe")), "\xef\xbf\xbd\xef\xbf\xbd");
  EXPECT_EQ(parsed_string(json_quote("cut \xe2\x9c")), "cut \xef\xbf\xbd");  // truncated sequence at the end
  EXPECT_EQ(parsed_string(json_quote("\xc0\xaf")).find('/'), std::string::npos);  // overlong '/' is not '/'
  EXPECT_EQ(parsed_string(json_quote("\xed\xa0\x80")).find("\xed\xa0\x80"), std::string::npos);  // a lone surrogate
}

// Protects: control characters (NUL, ESC, newlines, DEL, C1) never reach the line raw.
TEST(JsonQuote, ControlCharactersAreEscaped) {
  const std::string text = std::string("a\0b", 3) + "\x1b[31m\n\r\t\x7f" + "\xc2\x85" + "\"\\";
  const std::string quoted = json_quote(text);
  for (unsigned char c : quoted) EXPECT_TRUE(c >= 0x20 && c != 0x7f) << static_cast<int>(c) << " in " << quoted;
  EXPECT_EQ(quoted.find("\xc2\x85"), std::string::npos) << quoted;
  EXPECT_NE(quoted.find("\\u0000"), std::string::npos) << quoted;
  EXPECT_NE(quoted.find("\\u007f"), std::string::npos) << quoted;
  EXPECT_NE(quoted.find("\\u0085"), std::string::npos) << quoted;
  EXPECT_EQ(parsed_string(quoted), text);  // escaped, not lost
}

// The daemon's logger itself: stderr is redirected to a file for the test.
TEST(DaemonLogger, EveryJsonLineParses) {
  const fs::path file = fs::temp_directory_path() / ("anacald_json_log_" + std::to_string(::getpid()));
  std::fflush(stderr);
  const int saved = ::dup(2);
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ASSERT_GE(fd, 0);
  ::dup2(fd, 2);
  ::close(fd);
  {
    auto log = make_daemon_logger("json", "info");
    const std::vector<std::string> messages = {
        "plain text", "upload 3f ('f\xe9ld_\xff.fits', 5760 bytes) stored", std::string("nul \0 inside", 12),
        "ansi \x1b[2J and bell \a", "multi\nline\r\n", "\xc3\x28 \xa0\xa1 \xf0\x28\x8c\x28", "\x7f\xc2\x9f",
        "quote \" backslash \\ brace }"};
    for (const auto& m : messages) log->info("{}", m);
    log->warn("card OBJECT = '{}'", std::string("M\xe9sier 31"));
    log->flush();
    release_grpc_log();
  }
  std::fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  std::ifstream in(file, std::ios::binary);
  int lines = 0;
  for (std::string line; std::getline(in, line);) {
    ++lines;
    nlohmann::json j;
    ASSERT_NO_THROW(j = nlohmann::json::parse(line)) << line;
    EXPECT_TRUE(j.is_object());
    EXPECT_TRUE(j.contains("msg") && j["msg"].is_string()) << line;
  }
  EXPECT_EQ(lines, 9);
  fs::remove(file);
}

}  // namespace
}  // namespace anacal::server
