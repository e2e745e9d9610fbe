#include "web_files.h"

#include <filesystem>
#include <fstream>

#include "http_reply.h"
#include "io/read_file.h"
#include "nn/check.h"

namespace hoidini::server {

namespace fs = std::filesystem;

namespace {

std::string content_type(const fs::path& file) {
  static const std::map<std::string, std::string> kTypes = {
      {".html", "text/html; charset=utf-8"},  {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},         {".svg", "image/svg+xml"},
      {".png", "image/png"},                  {".ico", "image/x-icon"},
      {".glb", "model/gltf-binary"},          {".txt", "text/plain; charset=utf-8"}};
  const auto it = kTypes.find(file.extension().string());
  return it != kTypes.end() ? it->second : "text/plain; charset=utf-8";  // LICENSE and the like
}

// prefix + path, appended (GCC 12 warns falsely, -Wrestrict, on `"/" + path`).
std::string url_of(const char* prefix, const std::string& path) {
  std::string url = prefix;
  url += path;
  return url;
}

}  // namespace

WebFiles::WebFiles(const std::string& root) : root_(root) {
  const fs::path r(root);
  std::error_code ec;
  if (root.empty() || !fs::is_directory(r, ec)) return;
  for (auto it = fs::recursive_directory_iterator(r); it != fs::recursive_directory_iterator(); ++it) {
    const std::string name = it->path().filename().string();
    if (it->is_directory() && name == "node_modules") {
      it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file() || name == "package.json" || name == "package-lock.json" || name == "vendor.txt")
      continue;
    add(url_of("/", fs::relative(it->path(), r).generic_string()), it->path().string());
  }
  std::ifstream vendor(r / "vendor.txt");
  for (std::string line; std::getline(vendor, line);) {
    if (line.empty() || line[0] == '#') continue;
    const fs::path file = r / "node_modules" / line;
    HOI_CHECK(fs::is_regular_file(file, ec), file.string(),
              ": missing (vendor.txt names it; scripts/install-deps runs npm ci in client/web)");
    add(url_of("/vendor/", line), file.string());
  }
  if (const auto index = files_.find("/index.html"); index != files_.end()) files_["/"] = index->second;
}

void WebFiles::add(const std::string& url, const std::string& file) {
  WebFile f{io::read_file_or_fail(file, "web file"), content_type(file), ""};
  f.etag = etag_of(f.bytes);
  files_[url] = std::move(f);
}

const WebFile* WebFiles::find(const std::string& path) const {
  const auto it = files_.find(path);
  return it != files_.end() ? &it->second : nullptr;
}

}  // namespace hoidini::server
