#pragma once
// Write-then-rename: outputs appear complete or not at all, never half-written.
#include <string>

namespace anacal::io {

class AtomicOutput {
 public:
  // Fails with kAlreadyExists if `final_path` exists and !overwrite, and with kNotFound /
  // kPermissionDenied if its directory is missing or not writable. The temporary file sits in
  // the same directory (so rename is atomic) and is removed unless commit() is called.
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
};

}  // namespace anacal::io
