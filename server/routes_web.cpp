// The web page (docs/web-client.md): GET / and every file of web_files.h, public (the page asks for
// the API key itself), revalidated on each load (ETag, 304). Installed last: its pattern takes any
// path outside /v1/ that the other routes left, and a path with no file gets the 404 envelope.
#include "service.h"

namespace hoidini::server {

void Service::install_web_routes() {
  http_.Get(R"(/(?!v1/)(?:[A-Za-z0-9._-]+/)*[A-Za-z0-9._-]*)", handle("/{web}", [this](const httplib::Request& req,
                                                                                      httplib::Response& res) {
    const WebFile* f = web_.find(req.path);
    if (!f) return reply_error(res, {404, "NOT_FOUND", "No such resource: " + req.method + " " + req.path});
    reply_bytes(req, res, f->bytes, f->type, "no-cache", f->etag);
  }, true));
}

}  // namespace hoidini::server
