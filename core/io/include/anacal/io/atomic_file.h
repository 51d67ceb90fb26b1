#pragma once
// Write-then-rename: outputs appear complete or not at all, never half-written. Also the checks
// every writer of outputs derived from inputs makes before any work: an output must not be one of
// its inputs, and several outputs of one run must be distinct files.
#include <string>
#include <vector>

namespace anacal::io {

class AtomicOutput {
 public:
  // Fails with kAlreadyExists if `final_path` exists and !overwrite, and with kNotFound /
  // kPermissionDenied if its directory is missing or not writable. The temporary file sits in
  // the same directory (so rename is atomic) and is removed unless commit() is called, also when
  // the process dies of SIGINT/SIGTERM/SIGHUP once remove_temp_outputs_on_signals() was called.
  AtomicOutput(std::string final_path, bool overwrite);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::string& temp_path() const { return temp_path_; }
  const std::string& final_path() const { return final_path_; }
  void commit();  // rename temp -> final (re-checking the overwrite rule)

 private:
  std::string final_path_;
  std::string temp_path_;
  bool overwrite_;
  bool committed_ = false;
  int registry_slot_ = -1;  // in the signal cleanup registry, or -1
};

// The checks of AtomicOutput's constructor without creating anything, for callers that must refuse
// a bad output before uploading or measuring: kInvalidArgument (empty path, a directory name, a
// name too long), kNotFound (no such directory), kPermissionDenied (directory not writable),
// kAlreadyExists (exists and !overwrite; a directory in any case).
void check_output_path(const std::string& path, bool overwrite);

// kInvalidArgument naming both paths if `output` is the same file as one of `inputs`: the same
// device and inode (st_dev, st_ino), so also through symlinks and hard links. Writing it would
// replace the input. Paths that do not exist (yet) and empty paths never collide.
void check_output_not_input(const std::string& output, const std::vector<std::string>& inputs);

// kInvalidArgument naming both paths if two of `outputs` are the same file: the same inode when
// they exist, else the same name in the same directory (by the directory's device and inode).
// Empty paths and "-" (stdout) are skipped.
void check_outputs_distinct(const std::vector<std::string>& outputs);

// Installs handlers for SIGINT, SIGTERM and SIGHUP (those not ignored) that remove the temporary
// files of every live AtomicOutput and then let the signal end the process as before.
void remove_temp_outputs_on_signals();
// Removes those temporary files now; async-signal-safe (for signal handlers and _Exit paths).
void remove_temp_outputs() noexcept;

}  // namespace anacal::io
