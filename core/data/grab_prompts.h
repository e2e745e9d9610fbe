// Text prompts of GRAB sequences: the reference's grab_prompts.csv when the user has it (the
// released checkpoint was trained on those), else a template on GRAB's intent and object name.
#pragma once

#include <map>
#include <string>

namespace hoidini::data {

// Prompts: rows of a CSV in grab_prompts.csv's layout ("dp_ind,Prompt", dp_ind = "s5/mug_pass_1.npz"),
// or, without one, grab_template_prompt.
class GrabPrompts {
 public:
  GrabPrompts() = default;
  static GrabPrompts read_csv(const std::string& path);
  // The CSV's prompt of the sequence id ("s5/mug_pass_1"); an id the CSV lacks is an error.
  std::string prompt(const std::string& id, const std::string& intent, const std::string& object) const;
  bool from_csv() const { return !path_.empty(); }

 private:
  std::string path_;
  std::map<std::string, std::string> rows_;
};

// "The person is <verb phrase> <object>." for a GRAB intent and object name, e.g. ("staple",
// "stapler") -> "The person is stapling with a stapler.", ("pass", "cubemedium") -> "The person is
// passing a medium cube.". Fixes the reference's templates ("stapleing", "useing", "a apple").
std::string grab_template_prompt(const std::string& intent, const std::string& object);

}  // namespace hoidini::data
