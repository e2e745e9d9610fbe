// Writing a file so that no reader ever sees it half-written under its final name: the content goes
// to "<path>.partial", which is renamed into place only when everything was written; on failure the
// partial file is removed and an Error names the path. The content is synced (fsync) before the
// rename and the folder after it, so that a finished file survives a crash of the machine too.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace hoidini::nn {

void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write);

}  // namespace hoidini::nn
