// A textured object on disk, as a user's OBJ + MTL + image would be: a box (8 x 6 x 10 cm, base at
// z = 0) whose six faces each map the whole 8 x 8 checker PNG, so the file has 24 vertices (split at
// the texture seams) where the welded mesh has 8.
#pragma once

#include <fstream>
#include <string>

namespace hoidini::test {

// An 8 x 8 RGB PNG, red and blue squares (written once by a script with Python's zlib).
inline const std::string& checker_png() {
  static const unsigned char bytes[] = {
      0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00,
      0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0x08, 0x08, 0x02, 0x00, 0x00, 0x00, 0x4b, 0x6d, 0x29, 0xdc, 0x00,
      0x00, 0x00, 0x18, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0x60, 0x60, 0xf8, 0xff, 0x9f, 0x81, 0x01,
      0x0b, 0x89, 0x5d, 0x14, 0x2c, 0x3c, 0x08, 0x75, 0x00, 0x00, 0xe9, 0x30, 0x3f, 0xc1, 0x14, 0x23, 0xcc,
      0xde, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
  static const std::string png(reinterpret_cast<const char*>(bytes), sizeof bytes);
  return png;
}

// The box's OBJ text, its coordinates times `scale` (1000: a millimetre file), naming `mtl`.
inline std::string textured_box_obj(double scale = 1.0, const std::string& mtl = "box.mtl") {
  const double x = 0.04 * scale, y = 0.03 * scale, z = 0.10 * scale;
  const double quads[6][4][3] = {{{-x, -y, 0}, {-x, y, 0}, {x, y, 0}, {x, -y, 0}},  // each counter-clockwise
                                 {{-x, -y, z}, {x, -y, z}, {x, y, z}, {-x, y, z}},  // seen from outside
                                 {{-x, -y, 0}, {x, -y, 0}, {x, -y, z}, {-x, -y, z}},
                                 {{x, y, 0}, {-x, y, 0}, {-x, y, z}, {x, y, z}},
                                 {{-x, y, 0}, {-x, -y, 0}, {-x, -y, z}, {-x, y, z}},
                                 {{x, -y, 0}, {x, y, 0}, {x, y, z}, {x, -y, z}}};
  std::string s = "mtllib " + mtl + "\nusemtl checker\n";
  for (const auto& q : quads)
    for (const auto& p : q) s += "v " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + "\n";
  for (int f = 0; f < 6; ++f) s += "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n";
  for (int f = 0; f < 6; ++f) {
    const std::string a = std::to_string(4 * f + 1), b = std::to_string(4 * f + 2), c = std::to_string(4 * f + 3),
                      d = std::to_string(4 * f + 4);
    s += "f " + a + "/" + a + " " + b + "/" + b + " " + c + "/" + c + " " + d + "/" + d + "\n";
  }
  return s;
}

// Writes box.obj, box.mtl (map_Kd `texture`) and, unless `texture_bytes` is empty, the texture
// file into `dir`; returns the OBJ's path.
inline std::string write_textured_box(const std::string& dir, double scale = 1.0,
                                      const std::string& texture = "checker.png",
                                      const std::string& texture_bytes = checker_png()) {
  std::ofstream(dir + "/box.obj") << textured_box_obj(scale);
  std::ofstream(dir + "/box.mtl") << "newmtl checker\nKd 1 1 1\nmap_Kd " << texture << "\n";
  if (!texture_bytes.empty()) std::ofstream(dir + "/" + texture, std::ios::binary) << texture_bytes;
  return dir + "/box.obj";
}

}  // namespace hoidini::test
