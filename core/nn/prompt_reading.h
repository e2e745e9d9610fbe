// A prompt read onto a model's vocabulary before the text encoder sees it, so that a user's own words
// reach the model (docs/generate.md, "How the prompt is read"). Pieces are WordTokenizer::split's.
// Each piece, in order:
//   known     the vocabulary has it: it stays;
//   filler    a word without content for the model (please, could, you, just, ...; "can" before
//             "you" or "I"), or a punctuation mark the vocabulary lacks: dropped;
//   base      its base form (-s, -es, -ies, -ing, -ed, -'s) is in the vocabulary: that;
//   synonym   the lexicon's replacement for it or its base form ("grab" -> "pick up", "cup" ->
//             "mug", "sip" stays, "soda" -> "can"), when every word of it is in the vocabulary;
//   unknown   it stays, encodes as [UNK], and the reading names it.
// The reading also says how the prompt was understood: the first action, object and hand words of
// the text it gives the model, and the end state asked for.
#pragma once

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "nn/text_encoder.h"

namespace hoidini::nn {

struct PromptReading {
  std::string text;  // what the text encoder gets: the prompt itself when every piece is known
  std::vector<std::pair<std::string, std::string>> replaced;  // piece -> replacement (base or synonym)
  std::vector<std::string> dropped, unknown;
  std::string action, object, hand;  // "lift", "drink", ...; "mug", ...; "left", "right", "both"; "" for none
  std::vector<std::string> actions;  // every action asked for, in order, once each ("lift", "drink")
  bool asks(const std::string& a) const { return std::find(actions.begin(), actions.end(), a) != actions.end(); }
  // "at_start" when the text asks to put it back ("put ... back", "set ... back", "carry / bring /
  // move / slide ... back"), "on_table" for
  // "put ... down", "held" for a hold or keep after an action ("... and keep holding it"; the last
  // such request wins), "" otherwise.
  std::string end;
  // From the user's own words (not the model's): whether the prompt asks to move the object to
  // another spot on the table (a move / shift / carry verb, "elsewhere", or a put / set / place verb
  // with a direction), the direction in the person's frame ("left", "right", "away", "toward"; ""
  // for none; a move's only) and the distance stated ("20 cm", "ten centimetres", "0.3 m"; 0 for
  // none, in metres: a move's, or how high a lift goes).
  bool relocate = false;
  std::string direction;
  double distance_m = 0;
  // How much, in the user's words: "little" ("a little", "a bit", "slightly", "barely"), "high"
  // ("high", "higher", "overhead"), "" otherwise (the first such word).
  std::string degree;
  bool changed() const { return !replaced.empty() || !dropped.empty(); }
};

PromptReading read_prompt(const std::string& prompt, const WordTokenizer& vocabulary);

}  // namespace hoidini::nn
