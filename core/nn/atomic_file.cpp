#include "nn/atomic_file.h"

#include <filesystem>
#include <fstream>

#include "nn/check.h"

namespace hoidini::nn {

void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::string tmp = path + ".partial";
  bool ok;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    HOI_CHECK(out, path, ": cannot open for writing");
    try {
      write(out);
    } catch (...) {
      out.close();
      std::filesystem::remove(tmp);
      throw;
    }
    out.flush();
    ok = static_cast<bool>(out);
  }
  std::error_code ec;
  if (ok) std::filesystem::rename(tmp, path, ec);
  if (!ok || ec) std::filesystem::remove(tmp);
  HOI_CHECK(ok, path, ": write failed");
  HOI_CHECK(!ec, path, ": cannot move the written file into place (", ec.message(), ")");
}

}  // namespace hoidini::nn
