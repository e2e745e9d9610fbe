#include "job_store.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <iostream>

#include "io/read_file.h"
#include "nn/atomic_file.h"
#include "nn/check.h"
#include "output_folder.h"

namespace hoidini::server {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kFormatName = "hoidini-server-data";

void write_json(const std::string& path, const json& j) {
  const std::string text = j.dump(1, ' ', false, json::error_handler_t::replace) + "\n";
  nn::write_file_atomically(path, [&](std::ostream& o) { o.write(text.data(), std::streamsize(text.size())); });
}

json optional_time(const std::optional<Clock::time_point>& t) { return t ? json(rfc3339(*t)) : json(nullptr); }

std::optional<Clock::time_point> read_time(const json& j, const char* key) {
  if (!j.contains(key) || j[key].is_null()) return std::nullopt;
  const auto t = parse_rfc3339(j[key].get<std::string>());
  HOI_CHECK(t, "job record: ", key, " is not an RFC 3339 time");
  return t;
}

void check_format(const std::string& dir) {
  const std::string path = dir + "/FORMAT";
  if (!fs::exists(path)) {
    write_json(path, {{"format", kFormatName}, {"version", kDataFormatVersion}});
    return;
  }
  const json f = json::parse(io::read_file_or_fail(path, "data folder's format file"), nullptr, false);
  HOI_CHECK(f.is_object() && f.value("format", "") == kFormatName && f.contains("version") &&
                f["version"].is_number_integer(),
            path, ": not a hoidini-server data folder (expected {\"format\": \"", kFormatName, "\", \"version\": N})");
  const int v = f["version"].get<int>();
  HOI_CHECK(v <= kDataFormatVersion, dir, ": the data folder has format version ", v,
            ", newer than this server's ", kDataFormatVersion, "; run a newer hoidini-server or use another --data-dir");
}

}  // namespace

bool valid_id(const std::string& id) {
  if (id.size() < 2 || id.size() > 64) return false;
  if (!std::isalnum(static_cast<unsigned char>(id[0]))) return false;
  return std::all_of(id.begin(), id.end(), [](char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-'; });
}

json job_record_locked(const Job& job) {
  json r = {{"format", kDataFormatVersion},
            {"id", job.id},
            {"requestId", job.request_id},
            {"notifyUrl", job.notify_url},
            {"notifyPending", job.notify_pending},
            {"bodyHash", job.body_hash},
            {"sequence", job.sequence},
            {"body", job.body},
            {"request", job.request_echo},
            {"createTime", rfc3339(job.create_time)},
            {"updateTime", rfc3339(job.update_time)},
            {"state", state_name(job.state)},
            {"startTime", optional_time(job.start_time)},
            {"endTime", optional_time(job.end_time)},
            {"expireTime", optional_time(job.expire_time)},
            {"attempts", job.attempts},
            {"error", nullptr},
            {"result", job.result},
            {"expired", job.expired}};
  if (job.error)
    r["error"] = {{"code", static_cast<int>(job.error->code)}, {"message", job.error->message},
                  {"fieldViolations", job.error->violations}};
  return r;
}

std::shared_ptr<Job> job_from_record(const json& r) {
  HOI_CHECK(r.is_object() && r.value("format", 0) == kDataFormatVersion, "job record: not format ", kDataFormatVersion);
  auto job = std::make_shared<Job>();
  job->id = r.at("id").get<std::string>();
  HOI_CHECK(valid_id(job->id), "job record: bad id");
  job->request_id = r.at("requestId").get<std::string>();
  job->notify_url = r.value("notifyUrl", "");
  job->notify_pending = r.value("notifyPending", false);
  job->body_hash = r.at("bodyHash").get<std::string>();
  job->sequence = r.at("sequence").get<int64_t>();
  job->body = r.at("body");
  job->request_echo = r.at("request");
  job->create_time = *read_time(r, "createTime");
  job->update_time = read_time(r, "updateTime").value_or(job->create_time);
  const auto state = parse_state(r.at("state").get<std::string>());
  HOI_CHECK(state, "job record: unknown state");
  job->state = *state;
  job->start_time = read_time(r, "startTime");
  job->end_time = read_time(r, "endTime");
  job->expire_time = read_time(r, "expireTime");
  job->attempts = r.at("attempts").get<int64_t>();
  if (!r.at("error").is_null()) {
    const json& e = r["error"];
    job->error = JobError{static_cast<RpcCode>(e.at("code").get<int>()), e.at("message").get<std::string>(),
                          e.value("fieldViolations", json::array())};
  }
  job->result = r.at("result");
  job->expired = r.value("expired", false);
  return job;
}

JobStore::JobStore(std::string dir) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::create_directories(dir_ + "/jobs", ec);
  HOI_CHECK(!ec, dir_, ": cannot create the data folder (", ec.message(), ")");
  fs::create_directories(meshes_dir(), ec);
  HOI_CHECK(!ec, meshes_dir(), ": cannot create (", ec.message(), ")");
  // One server per folder: two would run the same queued jobs and overwrite each other's records.
  lock_fd_ = ::open((dir_ + "/LOCK").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  HOI_CHECK(lock_fd_ >= 0, dir_, "/LOCK: cannot open");
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(lock_fd_);
    HOI_FAIL(dir_, ": another hoidini-server uses this data folder (its LOCK is held); give this one another --data-dir");
  }
  check_format(dir_);
}

JobStore::~JobStore() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the lock
}

std::string JobStore::job_dir(const std::string& id) const {
  HOI_CHECK(valid_id(id), "job store: bad id");
  return dir_ + "/jobs/" + id;
}

std::vector<std::shared_ptr<Job>> JobStore::load(std::vector<std::string>& warnings) const {
  std::vector<std::shared_ptr<Job>> jobs;
  for (const fs::directory_entry& e : fs::directory_iterator(dir_ + "/jobs")) {
    const std::string path = e.path().string() + "/job.json";
    if (!e.is_directory() || !valid_id(e.path().filename().string())) continue;
    if (!fs::exists(path)) {  // accepted never: the record is the first thing written
      warnings.push_back(e.path().string() + ": no job.json, left alone");
      continue;
    }
    try {
      const json r = json::parse(io::read_file_or_fail(path, "job record"));
      auto job = job_from_record(r);
      HOI_CHECK(job->id == e.path().filename().string(), "the record's id is not its folder's");
      jobs.push_back(std::move(job));
    } catch (const std::exception& ex) {
      warnings.push_back(path + ": " + ex.what() + "; skipped");
    }
  }
  std::sort(jobs.begin(), jobs.end(), [](const auto& a, const auto& b) { return a->sequence < b->sequence; });
  return jobs;
}

void JobStore::write_record_locked(const Job& job) const {
  const std::string d = job_dir(job.id);
  std::error_code ec;
  fs::create_directories(d, ec);
  HOI_CHECK(!ec, d, ": cannot create (", ec.message(), ")");
  write_json(d + "/job.json", job_record_locked(job));
}

int64_t JobStore::write_result(const std::string& id, const api::GenerationResult& result) const {
  const std::string d = job_dir(id) + "/result";
  const std::vector<std::string> files = api::write_output_folder(d, result, result.timings);
  int64_t bytes = 0;
  for (const std::string& f : files) bytes += static_cast<int64_t>(fs::file_size(f));
  return bytes;
}

void JobStore::remove_result(const std::string& id) const {
  std::error_code ec;
  fs::remove_all(job_dir(id) + "/result", ec);
}

void JobStore::remove_job(const std::string& id) const {
  std::error_code ec;
  fs::remove_all(job_dir(id), ec);
}

std::string JobStore::result_path(const std::string& id, const std::string& file) const {
  const bool sample = file.rfind("sample_", 0) == 0 &&
                      std::all_of(file.begin() + 7, file.end(), [](char c) { return std::isalnum(c) || c == '.' || c == '_'; }) &&
                      file.find("..") == std::string::npos;
  HOI_CHECK(sample || file == "losses.csv" || file == "run.json", "job store: no result file '", file, "'");
  return job_dir(id) + "/result/" + file;
}

}  // namespace hoidini::server
