#include "anacal/io/atomic_file.h"

#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <utility>

#include "anacal/core/error.h"

namespace anacal::io {
namespace {

using core::ErrorCode;

std::atomic<unsigned> g_counter{0};

bool exists(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0;
}

[[noreturn]] void already_exists(const std::string& path) {
  core::fail(ErrorCode::kAlreadyExists, path + ": output file exists (overwrite not requested)");
}

struct OutputParts {
  std::string dir, base;
};

OutputParts split_output(const std::string& path) {
  if (path.empty()) core::fail(ErrorCode::kInvalidArgument, "empty output path");
  const auto slash = path.find_last_of('/');
  OutputParts p;
  p.dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  p.base = slash == std::string::npos ? path : path.substr(slash + 1);
  if (p.base.empty() || p.base == "." || p.base == "..")
    core::fail(ErrorCode::kInvalidArgument, path + ": output path names a directory");
  return p;
}

[[noreturn]] void bad_path(const std::string& path, int err) {
  core::fail(ErrorCode::kInvalidArgument, path + ": bad output path: " + std::strerror(err));
}

// Live temporary names for the signal handler: fixed storage (no allocation in the handler) and
// slot states changed only by atomic exchanges. 0 free, 1 being filled, 2 live, 3 taken by the
// handler (never reused: the process is ending).
constexpr int kSlots = 64;
struct Slot {
  std::atomic<int> state{0};
  char path[PATH_MAX];
};
Slot g_slots[kSlots];

int register_temp(const std::string& path) {
  if (path.size() >= PATH_MAX) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (!g_slots[i].state.compare_exchange_strong(expected, 1)) continue;
    std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
    g_slots[i].state.store(2);
    return i;
  }
  return -1;  // more than kSlots outputs at once: the rest are cleaned by their destructors only
}

void unregister_temp(int slot) {
  if (slot < 0) return;
  int expected = 2;
  g_slots[slot].state.compare_exchange_strong(expected, 0);
}

extern "C" void remove_temp_outputs_and_die(int sig) {
  remove_temp_outputs();
  ::raise(sig);  // SA_RESETHAND restored the default action; it ends the process on return
}

}  // namespace

void remove_temp_outputs() noexcept {
  for (Slot& s : g_slots) {
    int expected = 2;
    if (s.state.compare_exchange_strong(expected, 3)) ::unlink(s.path);
  }
}

void remove_temp_outputs_on_signals() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction previous {};
    if (::sigaction(sig, nullptr, &previous) != 0 || previous.sa_handler == SIG_IGN) continue;  // nohup, `cmd &`
    struct sigaction sa {};
    sa.sa_handler = remove_temp_outputs_and_die;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    ::sigaction(sig, &sa, nullptr);
  }
}

void check_output_path(const std::string& path, bool overwrite) {
  const OutputParts p = split_output(path);
  struct stat st {};
  if (::stat(p.dir.c_str(), &st) != 0) {
    const int err = errno;
    if (err == ENAMETOOLONG || err == ELOOP) bad_path(path, err);
    if (err == EACCES) core::fail(ErrorCode::kPermissionDenied, path + ": output directory '" + p.dir + "' is not accessible");
    core::fail(ErrorCode::kNotFound, path + ": output directory '" + p.dir + "' does not exist");
  }
  if (!S_ISDIR(st.st_mode)) core::fail(ErrorCode::kNotFound, path + ": '" + p.dir + "' is not a directory");
  if (::access(p.dir.c_str(), W_OK | X_OK) != 0)
    core::fail(ErrorCode::kPermissionDenied, path + ": output directory '" + p.dir + "' is not writable");
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) core::fail(ErrorCode::kAlreadyExists, path + ": is a directory");
    if (!overwrite) already_exists(path);
  } else if (errno == ENAMETOOLONG) {
    bad_path(path, errno);
  }
  // The temporary name adds ".", ".tmp.PID.N": it must fit as well.
  const long name_max = ::pathconf(p.dir.c_str(), _PC_NAME_MAX);
  if (name_max > 0 && static_cast<long>(p.base.size()) + 32 > name_max)
    core::fail(ErrorCode::kInvalidArgument, path + ": bad output path: the file name is longer than " +
                                                std::to_string(name_max - 32) + " characters");
}

void check_output_not_input(const std::string& output, const std::vector<std::string>& inputs) {
  struct stat out {};
  if (output.empty() || output == "-" || ::stat(output.c_str(), &out) != 0) return;
  for (const std::string& input : inputs) {
    struct stat in {};
    if (input.empty() || ::stat(input.c_str(), &in) != 0) continue;
    if (in.st_dev == out.st_dev && in.st_ino == out.st_ino)
      core::fail(ErrorCode::kInvalidArgument, output + ": the output is the input " + input +
                                                  " (the same file); writing it would replace the input; "
                                                  "choose another output name");
  }
}

void check_outputs_distinct(const std::vector<std::string>& outputs) {
  struct Identity {
    dev_t dev = 0;
    ino_t ino = 0;
    std::string name;  // empty for an existing file
    bool operator==(const Identity&) const = default;
  };
  auto identity = [](const std::string& path) -> std::optional<Identity> {
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0) return Identity{st.st_dev, st.st_ino, {}};
    const OutputParts p = split_output(path);
    if (::stat(p.dir.c_str(), &st) != 0) return std::nullopt;  // check_output_path reports it
    return Identity{st.st_dev, st.st_ino, p.base};
  };
  std::vector<std::pair<std::string, std::optional<Identity>>> seen;
  for (const std::string& path : outputs) {
    if (path.empty() || path == "-") continue;
    const std::optional<Identity> id = identity(path);
    for (const auto& [other, other_id] : seen)
      if ((id && other_id && *id == *other_id) || path == other)
        core::fail(ErrorCode::kInvalidArgument,
                   path + ": the same file as the output " + other + "; give each output its own name");
    seen.emplace_back(path, id);
  }
}

AtomicOutput::AtomicOutput(std::string final_path, bool overwrite)
    : final_path_(std::move(final_path)), overwrite_(overwrite) {
  check_output_path(final_path_, overwrite_);
  const OutputParts p = split_output(final_path_);
  // Hidden, same directory (rename stays atomic), unique per process and call.
  const std::string stem = (p.dir == "/" ? "/" : p.dir + "/") + "." + p.base + ".tmp." + std::to_string(::getpid()) + ".";
  do {
    temp_path_ = stem + std::to_string(g_counter.fetch_add(1));
  } while (exists(temp_path_));
  registry_slot_ = register_temp(temp_path_);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) ::unlink(temp_path_.c_str());
  unregister_temp(std::exchange(registry_slot_, -1));
}

void AtomicOutput::commit() {
  if (committed_) return;
  if (!exists(temp_path_))
    core::fail(ErrorCode::kInternal, final_path_ + ": temporary file " + temp_path_ + " vanished before commit");
  if (overwrite_) {
    if (::rename(temp_path_.c_str(), final_path_.c_str()) != 0)
      core::fail(ErrorCode::kPermissionDenied,
                 final_path_ + ": cannot rename temporary file into place (" + std::strerror(errno) + ")");
    committed_ = true;
    unregister_temp(std::exchange(registry_slot_, -1));
    return;
  }
  // No-clobber rename: another writer may have created the file since the constructor checked.
  if (::renameat2(AT_FDCWD, temp_path_.c_str(), AT_FDCWD, final_path_.c_str(), RENAME_NOREPLACE) == 0) {
    committed_ = true;
    unregister_temp(std::exchange(registry_slot_, -1));
    return;
  }
  int err = errno;
  if (err == EEXIST) already_exists(final_path_);
  if (err == EINVAL || err == ENOSYS || err == ENOTSUP) {
    // File systems without RENAME_NOREPLACE: a hard link fails if the target exists.
    if (::link(temp_path_.c_str(), final_path_.c_str()) == 0) {
      ::unlink(temp_path_.c_str());
      committed_ = true;
      unregister_temp(std::exchange(registry_slot_, -1));
      return;
    }
    err = errno;
    if (err == EEXIST) already_exists(final_path_);
    if (err == EPERM || err == ENOTSUP) {  // no hard links either: check, then rename
      if (exists(final_path_)) already_exists(final_path_);
      if (::rename(temp_path_.c_str(), final_path_.c_str()) == 0) {
        committed_ = true;
        unregister_temp(std::exchange(registry_slot_, -1));
        return;
      }
      err = errno;
    }
  }
  core::fail(ErrorCode::kPermissionDenied,
             final_path_ + ": cannot rename temporary file into place (" + std::strerror(err) + ")");
}

}  // namespace anacal::io
