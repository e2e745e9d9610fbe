"""The web page's files (server/web_files.h): served from the web root at /, the npm files that
vendor.txt names at /vendor/, with types, ETags and 304s; nothing else of the folder, no path outside
it, and a missing vendor file refused at start."""
import subprocess

import helpers


def _web_root(tmp_path):
    root = tmp_path / "web"
    (root / "lib").mkdir(parents=True)
    (root / "index.html").write_text("<!doctype html><title>t</title>")
    (root / "lib" / "app.js").write_text("export const x = 1;\n")
    (root / "style.css").write_text("body{}\n")
    (root / "package.json").write_text("{}")
    (root / "node_modules" / "three" / "build").mkdir(parents=True)
    (root / "node_modules" / "three" / "build" / "three.module.js").write_text("export {};\n")
    (root / "node_modules" / "three" / "build" / "unlisted.js").write_text("export {};\n")
    (root / "vendor.txt").write_text("# the page's npm files\nthree/build/three.module.js\n")
    return root


def test_the_page_and_its_vendor_files_are_served(server, tmp_path):
    root = _web_root(tmp_path)
    s = server("--web-root", root)
    for path, kind, text in [("/", "text/html", "<!doctype html>"), ("/index.html", "text/html", "<!doctype"),
                             ("/lib/app.js", "text/javascript", "export const x"), ("/style.css", "text/css", "body"),
                             ("/vendor/three/build/three.module.js", "text/javascript", "export {}")]:
        r = s.get(path)
        assert r.status_code == 200 and r.headers["Content-Type"].startswith(kind) and r.text.startswith(text), path
        assert r.headers["Cache-Control"] == "no-cache"
        again = s.get(path, headers={"If-None-Match": r.headers["ETag"]})
        assert again.status_code == 304 and again.content == b"", path
    for path in ["/package.json", "/vendor.txt", "/node_modules/three/build/three.module.js",
                 "/vendor/three/build/unlisted.js", "/lib", "/nope.html", "/../web/index.html", "/v1/index.html"]:
        helpers.assert_error(s.get(path), 404, "NOT_FOUND")
    # Files are read once at start: a change on disk shows after a restart, not before.
    (root / "index.html").write_text("changed")
    assert s.get("/").text.startswith("<!doctype html>")


def test_a_missing_vendor_file_is_refused_at_start(tmp_path):
    root = _web_root(tmp_path)
    (root / "vendor.txt").write_text("three/build/three.core.js\n")
    p = subprocess.run([helpers.SERVER, "--port", "0", "--data-dir", str(tmp_path / "d"), "--threads-per-job", "1",
                        "--web-root", str(root)], capture_output=True, text=True, timeout=30)
    assert p.returncode == 1 and "three.core.js: missing" in p.stderr and "install-deps" in p.stderr, p.stderr


def test_the_api_works_without_a_page(server, tmp_path):
    s = server("--web-root", tmp_path / "absent")
    helpers.assert_error(s.get("/"), 404, "NOT_FOUND")
    assert s.get("/healthz").status_code == 200
