// A whole file read into memory, the one reader every part of the project uses (the counterpart of
// nn::write_file_atomically). Bytes as they are on disk: no newline translation, no size cap (callers
// that take files from users check the size first).
#pragma once

#include <optional>
#include <string>

namespace hoidini::io {

// The file's bytes; nullopt when it cannot be opened (absent, a folder, no permission).
// Throws Error "<path>: read failed" when it opens but reading stops part-way (EIO).
std::optional<std::string> read_file(const std::string& path);

// The same, but a file that cannot be opened throws Error "<path>: cannot open the <what>".
std::string read_file_or_fail(const std::string& path, const char* what = "file");

}  // namespace hoidini::io
