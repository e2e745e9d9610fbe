#include "nn/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "nn/check.h"

namespace hoidini::nn {

namespace {

// fsync(2) of a file or a folder by its path; false when it cannot be opened or synced.
bool sync_path(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  return ok;
}

}  // namespace

void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::string tmp = path + ".partial";
  bool ok;
  std::string why;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    HOI_CHECK(out, path, ": cannot open for writing (", std::strerror(errno), ")");
    try {
      write(out);
    } catch (...) {
      out.close();
      std::filesystem::remove(tmp);
      throw;
    }
    out.flush();
    ok = static_cast<bool>(out);
    if (!ok) why = std::strerror(errno);  // the failed write(2)'s: "No space left on device", ...
  }
  if (ok && !sync_path(tmp)) ok = false, why = std::strerror(errno);  // the content on disk before the name points at it
  std::error_code ec;
  if (ok) std::filesystem::rename(tmp, path, ec);
  if (ok && !ec) {  // and the new name itself
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    sync_path(parent.empty() ? std::string(".") : parent.string());
  }
  if (!ok || ec) std::filesystem::remove(tmp);
  HOI_CHECK(ok, path, ": write failed (", why, ")");
  HOI_CHECK(!ec, path, ": cannot move the written file into place (", ec.message(), ")");
}

}  // namespace hoidini::nn
