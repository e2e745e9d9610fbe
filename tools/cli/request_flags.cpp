#include "request_flags.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <string>

#include "dno/pipeline.h"

namespace hoidini::cli {

namespace {

// A snake_case spelling of a lowerCamelCase path ("object.onTable" -> "object.on_table").
std::string snake(const std::string& camel) {
  std::string out;
  for (char c : camel) {
    if (std::isupper(static_cast<unsigned char>(c))) {
      out += '_';
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else {
      out += c;
    }
  }
  return out;
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// "goals[3].frame" -> 3 and "frame"; false for another field.
bool goal_field(const std::string& field, size_t& index, std::string& rest) {
  if (!starts_with(field, "goals[")) return false;
  const size_t close = field.find(']');
  if (close == std::string::npos) return false;
  const auto [end, ec] = std::from_chars(field.data() + 6, field.data() + close, index);
  if (ec != std::errc() || end != field.data() + close) return false;
  rest = close + 2 <= field.size() ? field.substr(close + 2) : "";
  return true;
}

}  // namespace

void add_dno_options(Args& args, api::DnoRequest& d) {
  args.option("--dno-steps", d.steps, "P1,P2",
              "DNO steps of phase 1 and phase 2 (default 200,200 for the embedded model,\n350,350 for the "
              "paper's)")
      .option("--dno-lr", d.lr, "L1,L2",
              "DNO's peak learning rates of phase 1 and phase 2 (default 0.3,0.3 for the\nembedded model, "
              "0.9,0.9 "
              "for the paper's)")
      .option("--cg-scale", d.cg_scale, "S",
              "classifier_guidance: step length of x0_hat per sampling step (default 2)")
      .option("--contact-refit", d.contact_refit, "N",
              "phase 2 refits the contact points to the hand's shape every N steps, 0 for\nnever (default 50 "
              "for the "
              "embedded model, 0 for the paper's; docs/dno.md)")
      .option("--grasp-refine", d.grasp_refine, "N",
              "phase 3 (hoidini, phase2_only): N steps of the grasp refinement of the\narms and fingers, 0 "
              "for none "
              "(default " +
                  std::to_string(dno::kEmbeddedGraspRefineSteps) +
                  " for the embedded model, 0 for\nthe paper's; docs/dno.md)")
      .option("--contact-candidates", d.contact_candidates, "N",
              "hoidini, phase2_only: noise candidates per sample; the first whose plain\nsample plans a "
              "contact is "
              "kept (default 8 for the embedded model, 1 for the\npaper's; docs/dno.md)")
      .custom(
          "--object-rest",
          [&d](const std::string& v) {
            if (v != "on" && v != "off") return std::string("must be on or off, got '") + v + "'";
            d.object_rest = v == "on";
            return std::string();
          },
          "on|off",
          "hoidini, phase2_only: the object rests until the hand moves it and after\nit is released (default "
          "on for the "
          "embedded model, off for the paper's; docs/dno.md)");
}

std::string parse_goal(const std::string& text, api::GoalRequest& g) {
  std::vector<std::string> parts;
  for (size_t a = 0;;) {
    const size_t b = text.find(':', a);
    parts.push_back(text.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  if (parts.size() != 2 && parts.size() != 3) return "must be FRAME:X,Y,Z[:QX,QY,QZ,QW]";
  if (!parse_value(parts[0], g.frame)) return "has a frame '" + parts[0] + "' that is not an integer";
  std::vector<std::string> xyz = split_list(parts[1]);
  if (xyz.size() != 3 || parts[1].find(",,") != std::string::npos) return "needs 3 comma-separated numbers for the position";
  for (int i = 0; i < 3; ++i)
    if (!parse_value(xyz[i], g.translation[i])) return "has a position value '" + xyz[i] + "' that is not a number";
  if (parts.size() == 3) {
    const std::vector<std::string> q = split_list(parts[2]);
    if (q.size() != 4) return "needs 4 comma-separated numbers (x, y, z, w) for the quaternion";
    std::array<double, 4> v{};
    for (int i = 0; i < 4; ++i)
      if (!parse_value(q[i], v[i])) return "has a quaternion value '" + q[i] + "' that is not a number";
    g.quaternion = v;
  }
  return "";
}

std::string flag_message(const api::FieldViolation& v, const FlagNames& names) {
  static const std::pair<const char*, const char*> kFlags[] = {
      {"prompt", "--prompt"},           {"object", "--object"},         {"frames", "--frames"},
      {"samples", "--samples"},         {"seed", "--seed"},             {"guidance", "--guidance"},
      {"tableHeight", "--table-height"}, {"mode", "--mode"},            {"threads", "--threads"},
      {"dno.steps[0]", "--dno-steps P1"}, {"dno.steps[1]", "--dno-steps P2"}, {"dno.lr[0]", "--dno-lr L1"},
      {"dno.lr[1]", "--dno-lr L2"},     {"dno.cgScale", "--cg-scale"},  {"dno.contactRefit", "--contact-refit"},
      {"dno.graspRefine", "--grasp-refine"}, {"dno.contactCandidates", "--contact-candidates"},
      {"dno.objectRest", "--object-rest"}};
  for (const auto& [field, flag] : kFlags)
    if (v.field == field || (starts_with(v.field, field) && v.field[std::string(field).size()] == '.'))
      return std::string(flag) + " " + v.description;
  size_t goal = 0;
  std::string rest;
  if (goal_field(v.field, goal, rest) && goal < names.goals.size())
    return "--goal '" + names.goals[goal] + "': " + (rest.empty() ? "" : rest + " ") + v.description;
  if (starts_with(v.field, "scene")) {
    const std::string where = v.field.size() > 6 ? snake(v.field.substr(6)) + " " : "";
    return (names.scene_file.empty() ? "the scene: " : names.scene_file + ": ") + where + v.description;
  }
  return api::violation_text(v);
}

std::string flag_messages(const std::vector<api::FieldViolation>& violations, const FlagNames& names) {
  std::string s;
  for (const api::FieldViolation& v : violations) s += (s.empty() ? "" : "; ") + flag_message(v, names);
  return s;
}

}  // namespace hoidini::cli
