// The web page's files (client/web; docs/web-client.md), read into memory once at start:
//   every regular file under the web root, at /<its relative path> ("/" is index.html), except
//   node_modules/, package.json, package-lock.json and vendor.txt;
//   each file that <root>/vendor.txt names (one path per line, relative to <root>/node_modules: the
//   pinned three.js files the page imports), at /vendor/<that path>.
// A request path is only ever looked up in this table, so it never reaches the filesystem. A root
// that does not exist serves no page (the API works without one); a vendor.txt entry that is missing
// throws Error naming it (scripts/install-deps runs the npm install that provides it).
#pragma once

#include <map>
#include <string>

namespace hoidini::server {

struct WebFile {
  std::string bytes;
  std::string type;  // Content-Type
  std::string etag;  // strong, of the content
};

class WebFiles {
 public:
  explicit WebFiles(const std::string& root);
  // The file at a request path, or nullptr.
  const WebFile* find(const std::string& path) const;
  bool empty() const { return files_.empty(); }
  const std::string& root() const { return root_; }

 private:
  void add(const std::string& url, const std::string& file);
  std::string root_;
  std::map<std::string, WebFile> files_;
};

}  // namespace hoidini::server
