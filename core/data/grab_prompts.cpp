#include "data/grab_prompts.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <set>
#include <vector>

#include "io/read_file.h"
#include "nn/check.h"

namespace hoidini::data {

namespace {

// One CSV record (RFC 4180 quoting) starting at pos; advances pos past its line end.
std::vector<std::string> csv_record(const std::string& text, size_t& pos, const std::string& path, int line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (; pos < text.size(); ++pos) {
    const char c = text[pos];
    if (quoted) {
      if (c != '"') {
        fields.back() += c;
      } else if (pos + 1 < text.size() && text[pos + 1] == '"') {
        fields.back() += '"';
        ++pos;
      } else {
        quoted = false;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else if (c == '\n') {
      ++pos;
      break;
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  HOI_CHECK(!quoted, path, ": line ", line, ": a quoted field is not closed");
  return fields;
}

struct Phrase {
  const char* verb;
  const char* after;  // after the object
};
// GRAB's intents; the reference's templates misspell several ("stapleing", "useing", "seting").
const std::map<std::string, Phrase>& intent_phrases() {
  static const std::map<std::string, Phrase> m = {
      {"offhand", {"holding", " with one hand"}},
      {"pass", {"passing", ""}},
      {"lift", {"lifting", ""}},
      {"drink", {"drinking from", ""}},
      {"brush", {"brushing with", ""}},
      {"eat", {"eating", ""}},
      {"peel", {"peeling", ""}},
      {"takepicture", {"taking a picture with", ""}},
      {"see", {"looking at", ""}},
      {"wear", {"wearing", ""}},
      {"play", {"playing with", ""}},
      {"clean", {"cleaning", ""}},
      {"browse", {"browsing", ""}},
      {"inspect", {"inspecting", ""}},
      {"pour", {"pouring from", ""}},
      {"use", {"using", ""}},
      {"on", {"switching on", ""}},
      {"switchON", {"switching on", ""}},
      {"cook", {"cooking with", ""}},
      {"toast", {"toasting with", ""}},
      {"staple", {"stapling with", ""}},
      {"squeeze", {"squeezing", ""}},
      {"set", {"setting", ""}},
      {"open", {"opening", ""}},
      {"chop", {"chopping with", ""}},
      {"screw", {"screwing in", ""}},
      {"call", {"making a call with", ""}},
      {"shake", {"shaking", ""}},
      {"fly", {"flying", ""}},
      {"stamp", {"stamping with", ""}},
  };
  return m;
}

// An unknown intent's gerund: "tie" -> "tying", "shave" -> "shaving" ("see" keeps its e), else + "ing".
std::string gerund(const std::string& verb) {
  const size_t n = verb.size();
  if (n >= 2 && verb.compare(n - 2, 2, "ie") == 0) return verb.substr(0, n - 2) + "ying";
  if (n >= 2 && verb[n - 1] == 'e' && verb[n - 2] != 'e' && verb[n - 2] != 'o' && verb[n - 2] != 'y')
    return verb.substr(0, n - 1) + "ing";
  return verb + "ing";
}

}  // namespace

GrabPrompts GrabPrompts::read_csv(const std::string& path) {
  const std::string text = io::read_file_or_fail(path, "prompts CSV");
  GrabPrompts p;
  p.path_ = path;
  size_t pos = 0;
  int line = 1;
  const std::vector<std::string> header = csv_record(text, pos, path, line);
  const auto column = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    HOI_CHECK(it != header.end(), path, ": no '", name,
              "' column (expected grab_prompts.csv's dp_ind,Prompt)");
    return static_cast<size_t>(it - header.begin());
  };
  const size_t id_col = column("dp_ind"), prompt_col = column("Prompt");
  while (pos < text.size()) {
    ++line;
    const std::vector<std::string> r = csv_record(text, pos, path, line);
    if (r.size() == 1 && r[0].empty()) continue;
    HOI_CHECK(r.size() == header.size(), path, ": line ", line, " has ", r.size(), " fields; expected ",
              header.size());
    std::string id = r[id_col];
    if (id.size() > 4 && id.compare(id.size() - 4, 4, ".npz") == 0) id.resize(id.size() - 4);
    HOI_CHECK(!r[prompt_col].empty(), path, ": line ", line, ": the prompt of '", id, "' is empty");
    HOI_CHECK(p.rows_.emplace(id, r[prompt_col]).second, path, ": line ", line, ": '", id, "' appears twice");
  }
  return p;
}

std::string GrabPrompts::prompt(const std::string& id, const std::string& intent,
                                const std::string& object) const {
  if (!from_csv()) return grab_template_prompt(intent, object);
  const auto it = rows_.find(id);
  HOI_CHECK(it != rows_.end(), path_, ": no prompt for sequence '", id, "'");
  return it->second;
}

std::string grab_template_prompt(const std::string& intent, const std::string& object) {
  // GRAB's object names: sizes as suffixes, compound words and plural-only nouns.
  static const std::map<std::string, std::string> kNames = {
      {"alarmclock", "alarm clock"},         {"waterbottle", "water bottle"},
      {"gamecontroller", "game controller"}, {"stanfordbunny", "Stanford bunny"},
      {"wineglass", "wine glass"},           {"fryingpan", "frying pan"},
      {"piggybank", "piggy bank"},           {"lightbulb", "light bulb"},
      {"rubberduck", "rubber duck"}};
  static const std::set<std::string> kPairs = {"binoculars", "eyeglasses", "headphones", "scissors"};
  std::string name = object, size;
  for (const char* s : {"small", "medium", "large"}) {
    const size_t n = std::strlen(s);
    if (name.size() > n && name.compare(name.size() - n, n, s) == 0) {
      size = s;
      name.resize(name.size() - n);
    }
  }
  if (const auto it = kNames.find(name); it != kNames.end()) name = it->second;
  std::string noun = size.empty() ? name : size + " " + name;
  std::string thing;
  if (kPairs.count(name)) {
    thing = "a pair of " + noun;
  } else {
    const bool vowel =
        !noun.empty() && std::strchr("aeiou", std::tolower(static_cast<unsigned char>(noun[0])));
    thing = (vowel ? "an " : "a ") + noun;
  }
  const auto it = intent_phrases().find(intent);
  const std::string verb = it != intent_phrases().end() ? it->second.verb : gerund(intent);
  const std::string after = it != intent_phrases().end() ? it->second.after : "";
  return "The person is " + verb + " " + thing + after + ".";
}

}  // namespace hoidini::data
