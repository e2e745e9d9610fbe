#include "nn/prompt_reading.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <optional>
#include <set>

namespace hoidini::nn {

namespace {

// Words without content for the model's prompts.
const std::set<std::string>& fillers() {
  static const std::set<std::string> s = {
      "please", "pls",  "could", "would", "will",  "you",   "kindly", "just",   "now",  "go",    "ahead", "ok",
      "okay",   "hey",  "i",     "me",    "we",    "let's", "lets",   "let",    "want", "like",  "so",    "some",
      "bit",    "little", "of",  "for",   "quick", "quickly", "gently", "carefully", "slowly", "then", "also", "too",
      "again",  "there", "here", "that",  "this",  "thing",  "object", "item",  "yourself", "be", "able", "do",
      "have",   "has",   "what's", "was",  "were",  "where", "if",    "as",     "all",  "around", "by", "about",
      "good",   "second", "high", "else",
      // What an object is made of or holds, where its kind is the word that counts ("the water bottle").
      "water",  "tea",   "cracker", "crackers", "slim", "tall", "small", "big"};
  return s;
}

// Replacements of words the vocabularies of our models may lack, by the vocabulary words they mean.
const std::map<std::string, std::string>& lexicon() {
  static const std::map<std::string, std::string> s = {
      // actions
      {"grab", "pick up"}, {"grasp", "pick up"}, {"get", "pick up"}, {"fetch", "pick up"}, {"hoist", "lift"},
      {"elevate", "lift"}, {"raise", "lift"}, {"pick", "pick"}, {"gulp", "drink"}, {"swig", "sip"},
      {"quaff", "drink"}, {"sup", "sip"}, {"taste", "sip"}, {"tip", "tilt"}, {"empty", "pour"}, {"spill", "pour"},
      {"decant", "pour"}, {"jiggle", "shake"}, {"rattle", "shake"}, {"wiggle", "shake"}, {"waggle", "shake"},
      {"jostle", "shake"}, {"agitate", "shake"}, {"switch", "pass"}, {"swap", "pass"}, {"transfer", "pass"},
      {"handover", "pass"}, {"check", "examine"}, {"study", "examine"}, {"observe", "examine"},
      {"scrutinize", "examine"}, {"scrutinise", "examine"}, {"view", "look"}, {"see", "look"}, {"peer", "look"},
      {"shift", "move"}, {"slide", "move"}, {"push", "move"}, {"nudge", "move"}, {"shove", "move"},
      {"reposition", "relocate"}, {"transport", "carry"}, {"haul", "carry"}, {"lug", "carry"},
      {"lower", "put down"}, {"drop", "put down"}, {"return", "put back"}, {"replace", "put back"},
      {"hold", "held"}, {"keep", "held"}, {"rotate", "turning"}, {"turn", "turning"}, {"spin", "turning"},
      // objects
      {"cup", "mug"}, {"teacup", "mug"}, {"coffee", "mug"}, {"soda", "can"}, {"coke", "can"}, {"cola", "can"},
      {"tin", "can"}, {"somewhere", "elsewhere"}, {"one", "hand"}, {"beer", "can"}, {"flask", "bottle"}, {"goblet", "glass"}, {"wineglass", "wine glass"},
      {"camcorder", "camera"}, {"cellphone", "phone"}, {"smartphone", "phone"}, {"mobile", "phone"},
      {"carton", "box"}, {"package", "box"}, {"crate", "box"}, {"basin", "bowl"}, {"dish", "bowl"},
      {"mallet", "hammer"}, {"sphere", "ball"},
      // hands and places
      {"your", "the"}, {"my", "the"}, {"his", "the"}, {"her", "the"}, {"their", "the"}, {"an", "a"},
      {"onto", "on"}, {"into", "in"}, {"lefthand", "left hand"}, {"righthand", "right hand"}};
  return s;
}

// Candidate base forms of a word, most specific first.
std::vector<std::string> base_forms(const std::string& w) {
  std::vector<std::string> out;
  const auto ends = [&](const std::string& s) { return w.size() > s.size() + 1 && w.compare(w.size() - s.size(), s.size(), s) == 0; };
  const auto cut = [&](size_t n) { return w.substr(0, w.size() - n); };
  if (ends("'s")) out.push_back(cut(2));
  if (ends("ies")) out.push_back(cut(3) + "y");
  if (ends("es")) out.push_back(cut(2));
  if (ends("s")) out.push_back(cut(1));
  if (ends("ing")) out.push_back(cut(3)), out.push_back(cut(3) + "e");
  if (ends("ed")) out.push_back(cut(2)), out.push_back(cut(1));
  // A doubled last consonant: "dropping" -> "drop", "shipped" -> "ship".
  for (const std::string& b : std::vector<std::string>(out))
    if (b.size() > 2 && b[b.size() - 1] == b[b.size() - 2]) out.push_back(b.substr(0, b.size() - 1));
  return out;
}

// Every word of a replacement is known.
bool all_known(const std::string& words, const WordTokenizer& v) {
  for (const std::string& p : WordTokenizer::split(words))
    if (v.encode(p, 3)[1] == v.unk_id()) return false;
  return true;
}

bool known(const std::string& piece, const WordTokenizer& v) { return v.encode(piece, 3)[1] != v.unk_id(); }

// Whether pieces[i] is "hand" used as a verb ("hand it to your right", "hand the bottle over"): an
// object or "over" follows, and no word before it makes it the noun ("the left hand", "other hand").
bool hands_over(const std::vector<std::string>& pieces, size_t i) {
  static const std::set<std::string> after = {"it", "over", "the", "this", "that", "them"};
  static const std::set<std::string> noun = {"left", "right", "other", "one", "the", "a", "each", "either", "same",
                                             "free", "both", "your", "my", "that", "this"};
  return pieces[i] == "hand" && i + 1 < pieces.size() && after.count(pieces[i + 1]) &&
         (i == 0 || !noun.count(pieces[i - 1]));
}

// Whether pieces[i] starts "to [your|the|my] [left|right|other] hand": where an object goes to a hand
// ("move it over to your left hand") it is handed over, not moved across the table.
bool to_a_hand(const std::vector<std::string>& pieces, size_t i) {
  static const std::set<std::string> whose = {"your", "the", "my", "his", "her", "their"};
  static const std::set<std::string> which = {"left", "right", "other"};
  if (pieces[i] != "to") return false;
  size_t k = i + 1;
  while (k < pieces.size() && whose.count(pieces[k])) ++k;
  if (k < pieces.size() && which.count(pieces[k])) ++k;
  return k < pieces.size() && (pieces[k] == "hand" || pieces[k] == "one") && k > i + 1;
}

// The words after "left" / "right" that make it a hand ("left hand", "the right one").
const std::set<std::string>& limb_words() {
  static const std::set<std::string> limb = {"hand", "hands", "one", "arm", "palm"};
  return limb;
}

// Whether pieces[i], "left" or "right", names a hand: a limb word follows, a possessive comes before
// ("to your left"), or the prompt passes it ("pass bowl left to right"); otherwise it is a direction
// ("15 cm to the left", understand_placement).
bool names_hand(const std::vector<std::string>& pieces, size_t i, bool passing) {
  static const std::set<std::string> whose = {"your", "my", "his", "her", "their"};
  if (pieces[i] != "left" && pieces[i] != "right") return false;
  return passing || (i + 1 < pieces.size() && limb_words().count(pieces[i + 1])) || (i > 0 && whose.count(pieces[i - 1]));
}

// The reading's action, object and hand from the words it gives the model.
void understand(PromptReading& r) {
  static const std::map<std::string, std::string> actions = {
      {"lift", "lift"},      {"raise", "lift"},    {"pick", "lift"},      {"drink", "drink"},  {"sip", "drink"},
      {"pour", "pour"},      {"tilt", "pour"},     {"shake", "shake"},    {"pass", "pass"},    {"move", "place"},
      {"relocate", "place"}, {"place", "place"},   {"put", "place"},      {"set", "place"},    {"carry", "carry"},
      {"examine", "inspect"}, {"inspect", "inspect"}, {"look", "inspect"}};
  static const std::set<std::string> objects = {"mug",   "bottle", "box",  "ball",  "bowl",  "can",
                                                "phone", "camera", "hammer", "glass", "cup"};
  bool putting = false;  // a put / set / place verb since the last end word
  bool carrying = false;  // a carry / bring / move / slide verb since then ("carry it back")
  const std::vector<std::string> pieces = WordTokenizer::split(r.text);
  for (size_t i = 0; i < pieces.size(); ++i) {
    const std::string& p = pieces[i];
    if ((hands_over(pieces, i) || to_a_hand(pieces, i)) && !r.asks("pass")) r.actions.push_back("pass");
    if (p == "put" || p == "set" || p == "place") putting = true;
    if (p == "carry" || p == "bring" || p == "move" || p == "slide") carrying = true;
    if (putting && (p == "back" || p == "down")) r.end = p == "back" ? "at_start" : "on_table", putting = false;
    if (carrying && p == "back") r.end = "at_start", carrying = false;
    // "... and keep holding it" (the lexicon reads hold / keep as "held"): after an action, held
    if (!r.actions.empty() && (p == "held" || p == "hold" || p == "holding" || p == "keep")) r.end = "held";
    if (actions.count(p) && !r.asks(actions.at(p))) r.actions.push_back(actions.at(p));
    if (r.action.empty() && actions.count(p)) r.action = actions.at(p);
    if (r.object.empty() && objects.count(p)) r.object = p == "glass" ? "wine_glass" : p;
    if (p == "both" || p == "two") r.hand = "both";
  }
  for (size_t i = 0; i < pieces.size() && r.hand.empty(); ++i)
    if (names_hand(pieces, i, r.asks("pass"))) r.hand = pieces[i];
}

// A number written as digits ("20", "0.3") or as a word up to fifty; nullopt otherwise.
std::optional<double> number_of(const std::string& w) {
  static const std::map<std::string, double> words = {
      {"one", 1},      {"two", 2},      {"three", 3},   {"four", 4},    {"five", 5},   {"six", 6},
      {"seven", 7},    {"eight", 8},    {"nine", 9},    {"ten", 10},    {"eleven", 11}, {"twelve", 12},
      {"fifteen", 15}, {"twenty", 20},  {"thirty", 30}, {"forty", 40},  {"fifty", 50}, {"half", 0.5}};
  if (const auto it = words.find(w); it != words.end()) return it->second;
  if (w.empty() || w.find_first_not_of("0123456789.") != std::string::npos || w.find_first_of("0123456789") == std::string::npos)
    return std::nullopt;
  try {
    return std::stod(w);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// Metres per unit word; 0 for none.
double unit_of(const std::string& w) {
  static const std::map<std::string, double> units = {
      {"cm", 0.01},          {"cms", 0.01},        {"centimetre", 0.01}, {"centimetres", 0.01}, {"centimeter", 0.01},
      {"centimeters", 0.01}, {"mm", 0.001},        {"millimetre", 0.001}, {"millimetres", 0.001},
      {"millimeter", 0.001}, {"millimeters", 0.001}, {"m", 1},            {"metre", 1},         {"metres", 1},
      {"meter", 1},          {"meters", 1},        {"inch", 0.0254},     {"inches", 0.0254}};
  const auto it = units.find(w);
  return it != units.end() ? it->second : 0;
}

// relocate, direction, distance_m and degree from the user's pieces (PromptReading).
void understand_placement(const std::vector<std::string>& pieces, PromptReading& r) {
  static const std::set<std::string> moving = {"move",   "moving", "moves",   "shift",     "slide",     "push",
                                               "nudge",  "carry",  "carries", "relocate", "reposition", "drag",
                                               "transport", "haul", "bring",  "shove"};
  static const std::set<std::string> putting = {"put", "set", "place", "lay", "stand"};
  static const std::map<std::string, std::string> directions = {
      {"away", "away"},     {"further", "away"},  {"farther", "away"}, {"forward", "away"},  {"forwards", "away"},
      {"front", "away"},    {"across", "away"},   {"toward", "toward"}, {"towards", "toward"}, {"closer", "toward"},
      {"nearer", "toward"}, {"near", "toward"}};
  static const std::map<std::string, std::string> degrees = {
      {"little", "little"}, {"bit", "little"}, {"slightly", "little"}, {"barely", "little"},
      {"high", "high"},     {"higher", "high"}, {"overhead", "high"}};
  bool verb = false, put = false, elsewhere = false, handed = false;
  for (size_t i = 0; i < pieces.size(); ++i) {
    const std::string& p = pieces[i];
    handed = handed || to_a_hand(pieces, i);
    const std::string next = i + 1 < pieces.size() ? pieces[i + 1] : "";
    if (const auto it = degrees.find(p); it != degrees.end() && r.degree.empty()) r.degree = it->second;
    verb = verb || moving.count(p) > 0;
    put = put || putting.count(p) > 0;
    elsewhere = elsewhere || p == "elsewhere" || (p == "else" && i > 0 && pieces[i - 1] == "somewhere") ||
                ((p == "other" || p == "opposite") && next == "side");
    std::string d;
    if ((p == "left" || p == "right") && !limb_words().count(next)) d = p;
    if (const auto it = directions.find(p); it != directions.end()) d = it->second;
    if ((p == "other" || p == "opposite") && next == "side") d = "away";
    if (r.direction.empty()) r.direction = d;
    if (r.distance_m == 0) {
      // "20 cm", "ten centimetres", and "20cm" in one piece
      const size_t digits = p.find_first_not_of("0123456789.");
      std::string written = p;  // the pieces split "0.3" into "0", ".", "3"
      if (i >= 2 && pieces[i - 1] == "." && number_of(pieces[i - 2]) && digits == std::string::npos)
        written = pieces[i - 2] + "." + p;
      std::optional<double> n = number_of(written);
      // "twenty five": the tens word before a units word adds to it
      if (n && *n < 10 && i > 0 && number_of(pieces[i - 1]).value_or(0) >= 20) *n += *number_of(pieces[i - 1]);
      if (n && unit_of(next) > 0) r.distance_m = *n * unit_of(next);
      else if (digits != std::string::npos && digits > 0 && unit_of(p.substr(digits)) > 0)
        if (const auto m = number_of(p.substr(0, digits))) r.distance_m = *m * unit_of(p.substr(digits));
    }
  }
  // "move it to your left hand": the moving verb is the hand-over's (understand reads the pass)
  r.relocate = (verb && !handed) || elsewhere || (put && !r.direction.empty());
  if (!r.relocate) r.direction.clear();
  if (handed && !put) {
    r.actions.erase(std::remove(r.actions.begin(), r.actions.end(), "place"), r.actions.end());
    if (r.action == "place") r.action = "pass";
  }
}

}  // namespace

PromptReading read_prompt(const std::string& prompt, const WordTokenizer& v) {
  PromptReading r;
  const std::vector<std::string> pieces = WordTokenizer::split(prompt);
  std::vector<std::string> words;
  for (size_t i = 0; i < pieces.size(); ++i) {
    const std::string& p = pieces[i];
    const bool modal_can = p == "can" && i + 1 < pieces.size() &&
                           (pieces[i + 1] == "you" || pieces[i + 1] == "i" || pieces[i + 1] == "we");
    if (known(p, v) && !modal_can) {
      words.push_back(p);
      continue;
    }
    const bool punctuation = p.size() == 1 && !std::isalnum(static_cast<unsigned char>(p[0]));
    if (fillers().count(p) || modal_can || punctuation) {
      r.dropped.push_back(p);
      continue;
    }
    std::string with;
    for (const std::string& b : base_forms(p))
      if (with.empty() && known(b, v)) with = b;
    for (const std::string& form : [&] {
           std::vector<std::string> f{p};
           for (const std::string& b : base_forms(p)) f.push_back(b);
           return f;
         }()) {
      const auto it = lexicon().find(form);
      if (with.empty() && it != lexicon().end() && all_known(it->second, v)) with = it->second;
    }
    if (with.empty()) {
      r.unknown.push_back(p);
      words.push_back(p);
      continue;
    }
    r.replaced.emplace_back(p, with);
    words.push_back(with);
  }
  if (r.changed()) {
    for (const std::string& w : words) r.text += (r.text.empty() ? "" : " ") + w;
  } else {
    r.text = prompt;
  }
  understand(r);
  understand_placement(pieces, r);
  return r;
}

}  // namespace hoidini::nn
