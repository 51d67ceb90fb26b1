#pragma once
// The upload spool of MeasurementService: finished uploads, their bytes and their expiry.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <stop_token>
#include <string>
#include <thread>

namespace anacal::server {

// Finished uploads in env.spool_dir: `<id>.fits`, written as `.<id>.part` and renamed when the
// size and SHA-256 check out. An entry removes its file when the last user lets go, so a
// DeleteUpload or expiry during a measurement never pulls the file from under it.
//
// Bytes are counted per client (the peer identity, see client_identity()): all uploads held and
// in progress stay within max_bytes, one client's within max_bytes_per_client. A background
// thread drops entries when their TTL ends (not only on the next spool call). The spool holds an
// exclusive lock on `<dir>/.anacald-spool.lock` for its lifetime, so the start-up sweep of leftovers
// never touches the files of another daemon sharing the directory.
class UploadSpool {
 public:
  // Bytes held (reserved or stored), in all and per client; shared with the entries, which give
  // theirs back when they go.
  struct Ledger {
    std::mutex mutex;
    std::int64_t total = 0;
    std::map<std::string, std::int64_t> by_client;
    void give_back(const std::string& client, std::int64_t bytes);
  };

  struct Entry {
    std::string id, file_name, client;
    std::filesystem::path path;
    std::int64_t bytes = 0;
    std::string sha256;
    std::chrono::steady_clock::time_point expires;
    std::shared_ptr<Ledger> ledger;  // given back on destruction
    ~Entry();
  };

  // What the start-up sweep removed (files a killed daemon left behind).
  struct Leftovers {
    std::size_t files = 0;
    std::int64_t bytes = 0;
  };

  // max_bytes_per_client <= 0: no per-client quota beyond max_bytes. kFailedPrecondition when
  // another spool (another daemon) holds the directory's lock, kPermissionDenied when the lock
  // file cannot be created.
  UploadSpool(std::filesystem::path dir, std::int64_t max_bytes, double ttl_s, std::int64_t max_bytes_per_client = 0);
  ~UploadSpool();
  UploadSpool(const UploadSpool&) = delete;
  UploadSpool& operator=(const UploadSpool&) = delete;

  // Reserves `bytes` of spool space for an upload in progress by `client`: kResourceExhausted
  // naming max_spool_bytes or max_spool_bytes_per_client when either would be exceeded.
  void reserve(const std::string& client, std::int64_t bytes);
  void unreserve(const std::string& client, std::int64_t bytes);
  // Takes over a reservation of `bytes` by `client`.
  std::shared_ptr<Entry> add(std::string client, std::string id, std::string file_name, std::filesystem::path path,
                             std::int64_t bytes, std::string sha256);
  std::shared_ptr<Entry> find(const std::string& id);  // kNotFound naming the id (expired ones too)
  bool remove(const std::string& id);
  std::size_t expire();  // drops expired entries; returns how many
  std::int64_t bytes_held() const;
  std::int64_t bytes_held(const std::string& client) const;
  std::size_t size() const;
  const std::filesystem::path& dir() const { return dir_; }
  double ttl_s() const { return ttl_s_; }

  // Removes the files a previous daemon left in the directory: `.<id>.part` (uploads in
  // progress), `<id>.fits` (finished uploads nobody knows any more) and `.<id>.fits|.ecsv`
  // (MeasureImage output being streamed), and SimulationService's `simulate-<n>-<n>/` output
  // directories (their files count). Other files are left alone. Call once, before serving.
  Leftovers remove_leftovers();
  // Whether `name` is one of the spool's own file names (the patterns above).
  static bool is_spool_file_name(const std::string& name);
  static bool is_simulation_dir_name(const std::string& name);

 private:
  void expiry_loop(std::stop_token stop);

  std::filesystem::path dir_;
  std::int64_t max_bytes_, max_bytes_per_client_;
  double ttl_s_;
  int lock_fd_ = -1;
  std::shared_ptr<Ledger> ledger_ = std::make_shared<Ledger>();
  mutable std::mutex mutex_;
  std::condition_variable_any entries_changed_;  // wakes the expiry thread for a new earliest expiry
  std::map<std::string, std::shared_ptr<Entry>> entries_;
  std::uint64_t additions_ = 0;  // under mutex_
  std::jthread expiry_;  // last: stopped and joined before the members it uses go
};

// One upload being received into `spool`: until commit(), the destructor removes its file (the
// `.<id>.part`, or wherever moved_to() said it went) and gives its reservation back, so every exit
// path of UploadImage (an error, an exception of any type, a failed rename) leaves the spool clean.
class PendingUpload {
 public:
  PendingUpload(UploadSpool& spool, std::string client, std::string id);
  ~PendingUpload();
  PendingUpload(const PendingUpload&) = delete;
  PendingUpload& operator=(const PendingUpload&) = delete;

  const std::string& id() const { return id_; }
  const std::filesystem::path& path() const { return path_; }  // `<spool>/.<id>.part` at first
  void reserve(std::int64_t bytes);  // UploadSpool::reserve for the client; given back unless committed
  // Renames the received file to `<spool>/<id>.fits` and hands it and the reservation (`bytes`,
  // what reserve() was given) to a spool entry; from here on the entry owns both.
  std::shared_ptr<UploadSpool::Entry> commit(std::string file_name, std::int64_t bytes, std::string sha256);

 private:
  UploadSpool& spool_;
  std::string client_, id_;
  std::filesystem::path path_;
  std::int64_t reserved_ = 0;
  bool committed_ = false;
};

}  // namespace anacal::server
