// anacald: the AnaCal/FPFS weak-lensing measurement daemon. See docs/anacald.md.
#include <iostream>

#include "daemon.h"

int main(int argc, char** argv) {
  // Before any thread exists, so that every thread inherits the mask and only sigwait sees them.
  anacal::server::block_shutdown_signals();
  const auto parsed = anacal::server::parse_command_line(argc, argv);
  if (!parsed.config) {
    (parsed.exit_code == 0 ? std::cout : std::cerr) << parsed.output;
    return parsed.exit_code == 0 ? 0 : anacal::server::kExitUsage;
  }
  try {
    return anacal::server::run_daemon(*parsed.config);
  } catch (const std::exception& e) {
    std::cerr << "anacald: internal error: " << e.what() << "\n";
    return anacal::server::kExitStartupFailed;
  }
}
