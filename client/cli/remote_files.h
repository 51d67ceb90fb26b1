#pragma once
// Local files rebuilt from streamed anacal.v1 FileChunks: each written to a temporary beside its
// final name, checked against the last chunk's size and SHA-256 (kDataLoss otherwise), and renamed
// only by commit_all() once the whole call succeeded, so an interrupted call leaves nothing.
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "anacal/core/sha256.h"
#include "anacal/io/atomic_file.h"
#include "anacal/v1/common.pb.h"

namespace anacal::cli {

class StreamedFiles {
 public:
  // `targets`: logical chunk name ("image", "truth", ...) -> local path; other names are refused.
  StreamedFiles(std::map<std::string, std::string> targets, bool overwrite);
  void add(const v1::FileChunk& chunk);
  void commit_all();  // kDataLoss if a target did not arrive complete

 private:
  struct Sink {
    std::unique_ptr<io::AtomicOutput> output;
    std::ofstream stream;
    core::Sha256 sha;
    std::int64_t bytes = 0;
    bool complete = false;
  };
  std::map<std::string, std::string> targets_;
  bool overwrite_;
  std::map<std::string, Sink> sinks_;
};

}  // namespace anacal::cli
