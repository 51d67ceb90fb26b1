#pragma once
// The real anacald binary as a subprocess for loopback tests (TF Serving's pattern): started with
// the given arguments, stdout and stderr in DIR/anacald.log, killed (SIGKILL) if still running
// when the object goes away.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace anacal::testing {

inline std::string slurp_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class DaemonProcess {
 public:
  DaemonProcess(const std::string& binary, const std::filesystem::path& dir, std::vector<std::string> args)
      : log_(dir / "anacald.log") {
    std::filesystem::create_directories(dir);
    std::vector<std::string> argv = {binary};
    argv.insert(argv.end(), args.begin(), args.end());
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      std::vector<char*> cargv;
      for (auto& a : argv) cargv.push_back(a.data());
      cargv.push_back(nullptr);
      ::execv(cargv[0], cargv.data());
      ::_exit(127);
    }
  }
  ~DaemonProcess() { kill(); }
  DaemonProcess(const DaemonProcess&) = delete;
  DaemonProcess& operator=(const DaemonProcess&) = delete;

  // The port from the port file once it appears; -1 if the process exits first or 20 s pass.
  int wait_port(const std::filesystem::path& port_file) {
    for (int i = 0; i < 2000; ++i) {
      if (std::filesystem::exists(port_file)) return std::stoi(slurp_file(port_file));
      if (poll_exit()) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }
  // Waits for a file (e.g. a unix socket) to appear; false if the process exits first or 20 s pass.
  bool wait_file(const std::filesystem::path& p) {
    for (int i = 0; i < 2000; ++i) {
      if (std::filesystem::exists(p)) return true;
      if (poll_exit()) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }
  // Exit code (or 128 + signal); -1 if still running after 20 s.
  int wait_exit() {
    for (int i = 0; i < 2000; ++i) {
      if (poll_exit()) return status_;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }
  void signal(int sig) {
    if (!exited_) ::kill(pid_, sig);
  }
  void kill() {
    if (pid_ <= 0 || exited_) return;
    ::kill(pid_, SIGKILL);
    int st = 0;
    ::waitpid(pid_, &st, 0);
    exited_ = true;
    status_ = 128 + SIGKILL;
  }
  std::string log() const { return slurp_file(log_); }

 private:
  bool poll_exit() {
    if (exited_) return true;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {
      exited_ = true;
      status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      return true;
    }
    return false;
  }
  std::filesystem::path log_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = -1;
};

// anacald started to listen on 127.0.0.1 at a kernel-picked port (its port file DIR/port), and that
// port waited for: the start block the loopback tests repeated. port() is -1 when the daemon
// exited before listening or 20 s passed (log() says why).
class ListeningDaemon : public DaemonProcess {
 public:
  ListeningDaemon(const std::string& binary, const std::filesystem::path& dir, std::vector<std::string> args)
      : DaemonProcess(binary, dir, listen_args(dir, std::move(args))), port_(wait_port(dir / "port")) {}

  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

 private:
  static std::vector<std::string> listen_args(const std::filesystem::path& dir, std::vector<std::string> args) {
    args.insert(args.begin(), {"--listen", "127.0.0.1:0", "--port-file", (dir / "port").string()});
    return args;
  }
  int port_;
};

}  // namespace anacal::testing
