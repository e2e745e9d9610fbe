// The service's data folder (docs/http-api.md#durability), the only place jobs live between runs:
//   <dir>/FORMAT                 {"format": "hoidini-server-data", "version": 1}; a newer version is refused
//   <dir>/LOCK                   held (flock) by the one server using the folder; a second is refused
//   <dir>/jobs/<id>/job.json     the job's record: its accepted body, state, times, error, result summary
//   <dir>/jobs/<id>/result/      the result folder (api/output_folder.h: sample_<k>.json|.glb, losses.csv, run.json)
//   <dir>/meshes/<id>.bin|.json  uploaded meshes and their descriptions (mesh_store.h)
// Every file is written atomically and synced (nn::write_file_atomically), a job's results before
// the record that says SUCCEEDED, so a crash at any point leaves each job as it was before the
// write or after it. Ids reach paths only after valid_id(). Throws hoidini::Error naming the file.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "generator.h"
#include "job.h"

namespace hoidini::server {

inline constexpr int kDataFormatVersion = 1;

// Job and mesh ids: 2..64 of [a-z0-9-], starting with a letter or digit (no '.', '/', ':').
bool valid_id(const std::string& id);

class JobStore {
 public:
  // Creates the folder (and its FORMAT) when missing; refuses a folder of another format or a
  // newer version with an Error that says which.
  explicit JobStore(std::string dir);
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  // Every job on disk, in acceptance order, as it was last written; a record that cannot be read
  // is skipped with a warning line on stderr (`warnings` gets it too).
  std::vector<std::shared_ptr<Job>> load(std::vector<std::string>& warnings) const;
  // Writes the job's record (caller holds job.mutex).
  void write_record_locked(const Job& job) const;
  // Writes the result folder; returns its size in bytes.
  int64_t write_result(const std::string& id, const api::GenerationResult& result) const;
  // Removes the result folder (retention); the record stays as a tombstone.
  void remove_result(const std::string& id) const;
  // Removes the job entirely (DELETE).
  void remove_job(const std::string& id) const;

  // A result file's path ("sample_0.glb", "losses.csv"); the name must be one of those written.
  std::string result_path(const std::string& id, const std::string& file) const;
  const std::string& dir() const { return dir_; }
  std::string meshes_dir() const { return dir_ + "/meshes"; }

 private:
  std::string job_dir(const std::string& id) const;
  std::string dir_;
  int lock_fd_ = -1;
};

// The record's JSON (job.json) and back; from_record throws Error on a malformed record.
nlohmann::json job_record_locked(const Job& job);
std::shared_ptr<Job> job_from_record(const nlohmann::json& record);

}  // namespace hoidini::server
