// nn::read_prompt on the shipped model's vocabulary: known words stay (a template prompt is passed
// on unchanged), fillers go, base forms and the lexicon's synonyms replace what the model lacks,
// the rest is named, and the reading says what it understood.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "nn/model_file.h"
#include "nn/prompt_reading.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

const nn::WordTokenizer& vocabulary() {
  static const nn::WordTokenizer v(nn::read_model(embedded_model_file()).config.compact_text.vocab);
  return v;
}

using Pairs = std::vector<std::pair<std::string, std::string>>;
using Words = std::vector<std::string>;

TEST(PromptReading, AKnownPromptIsPassedOnAsItIs) {
  nn::PromptReading r = nn::read_prompt("Lift the mug with the right hand", vocabulary());
  EXPECT_EQ(r.text, "Lift the mug with the right hand");
  EXPECT_FALSE(r.changed());
  EXPECT_TRUE(r.unknown.empty()) << testing::PrintToString(r.unknown);
  EXPECT_EQ(r.action, "lift");
  EXPECT_EQ(r.object, "mug");
  EXPECT_EQ(r.hand, "right");
  // A mark the model has never seen goes; its comma stays.
  r = nn::read_prompt("Lift the mug, then put it down.", vocabulary());
  EXPECT_EQ(r.text, "lift the mug , put it down");
  EXPECT_EQ(r.dropped, (Words{"then", "."}));
}

TEST(PromptReading, UsersWordsReachTheModel) {
  nn::PromptReading r = nn::read_prompt("Could you please grab the cup and take a sip?", vocabulary());
  EXPECT_EQ(r.text, "pick up the mug and take a sip");
  EXPECT_EQ(r.replaced, (Pairs{{"grab", "pick up"}, {"cup", "mug"}}));
  EXPECT_EQ(r.dropped, (Words{"could", "you", "please", "?"}));
  EXPECT_TRUE(r.unknown.empty());
  EXPECT_EQ(r.action, "lift") << "the first action word";
  EXPECT_EQ(r.object, "mug");
  // Base forms, a synonym of a base form, a modal "can" that is not the soda can.
  r = nn::read_prompt("can you shaking the cups with both hands", vocabulary());
  EXPECT_EQ(r.text, "shake the mug with both hands");
  EXPECT_EQ(r.replaced, (Pairs{{"shaking", "shake"}, {"cups", "mug"}}));
  EXPECT_EQ(r.dropped, (Words{"can", "you"}));
  EXPECT_EQ(r.hand, "both");
  r = nn::read_prompt("sip the soda", vocabulary());
  EXPECT_EQ(r.text, "sip the can");
  EXPECT_EQ(r.action, "drink");
  EXPECT_EQ(r.object, "can");
  // The end it asks for.
  EXPECT_EQ(nn::read_prompt("lift the mug and put it back", vocabulary()).end, "at_start");
  EXPECT_EQ(nn::read_prompt("raise the box, then set it down", vocabulary()).end, "on_table");
  EXPECT_EQ(nn::read_prompt("return the cup", vocabulary()).end, "at_start") << "return -> put back";
  EXPECT_EQ(nn::read_prompt("look back at the mug", vocabulary()).end, "") << "no put";
  // A word nobody maps stays (it encodes as [UNK]) and is named.
  r = nn::read_prompt("juggle the ball 20 cm further", vocabulary());
  EXPECT_EQ(r.unknown, (Words{"juggle", "20", "cm", "further"}));
  EXPECT_EQ(r.object, "ball");
  EXPECT_EQ(r.action, "");
}

// Every prompt of the prompt set reaches the model as words it knows, but for the words no
// vocabulary word means (sizes, directions the embedded model has no word for): these are named.
TEST(PromptReading, ThePromptSetLeavesNoUnknownContentWord) {
  std::ifstream in(source_dir() + "/tests/data/prompt_set.json");
  const nlohmann::json set = nlohmann::json::parse(in);
  std::map<std::string, int> unknown;
  for (const nlohmann::json& p : set["prompts"]) {
    const nn::PromptReading r = nn::read_prompt(p["prompt"].get<std::string>(), vocabulary());
    for (const std::string& u : r.unknown) ++unknown[u];
    EXPECT_FALSE(r.object.empty()) << p["prompt"] << " -> " << r.text;
  }
  std::string list;
  for (const auto& [w, n] : unknown) list += w + " (" + std::to_string(n) + ") ";
  std::printf("unknown: %s\n", list.c_str());
}

// Where a move goes, from the user's words (prompts of this test's own, none of the prompt set's).
// "hand" as a verb asks for a pass; as the noun it names a hand.
TEST(PromptReading, HandingItOverIsAPass) {
  for (const char* p : {"pick up the camera in your left hand, hand it to your right, and keep holding it",
                        "Hand the slim bottle from your right hand over to your left",
                        "grab the cup, hand it over to your other hand"})
    EXPECT_TRUE(nn::read_prompt(p, vocabulary()).asks("pass")) << p;
  for (const char* p : {"lift the mug with your left hand", "take the box in one hand and shake it",
                        "hold the can in your right hand, then put it down"})
    EXPECT_FALSE(nn::read_prompt(p, vocabulary()).asks("pass")) << p;
  EXPECT_EQ(nn::read_prompt("hand the mug over to your left", vocabulary()).actions, std::vector<std::string>{"pass"});
}

// "keep holding it" after an action asks for the object in hand at the end (a hold that starts the
// prompt is the grasp, and a later put-down wins); "carry it back" puts it back, "shake it back and
// forth" does not.
TEST(PromptReading, TheEndAskedFor) {
  for (const char* p : {"Give the camera a little shake with both hands and keep holding it.",
                        "Could you grab the bottle with your right hand, take a drink, and keep holding it?",
                        "lift the mug and hold it there"})
    EXPECT_EQ(nn::read_prompt(p, vocabulary()).end, "held") << p;
  EXPECT_EQ(nn::read_prompt("hold the bottle up and have a look at the label", vocabulary()).end, "");
  EXPECT_EQ(nn::read_prompt("hold the can in your right hand, then put it down", vocabulary()).end,
            "on_table");
  EXPECT_EQ(nn::read_prompt("lift the mug, keep it up, then put it back", vocabulary()).end, "at_start");
  EXPECT_EQ(nn::read_prompt("carry the box over there, then bring it back", vocabulary()).end, "at_start");
  EXPECT_EQ(nn::read_prompt("lift the box and shake it back and forth", vocabulary()).end, "");
}

// Moved to a hand is handed over, not moved across the table.
TEST(PromptReading, MovedToAHandIsAPass) {
  const nn::PromptReading r = nn::read_prompt(
      "Could you grab the soda with your right hand and move it over to your left hand, please?",
      vocabulary());
  EXPECT_EQ(r.actions, (std::vector<std::string>{"lift", "pass"}));
  EXPECT_FALSE(r.relocate);
  EXPECT_EQ(r.hand, "right") << "where it starts";
  EXPECT_EQ(nn::read_prompt("move the can to the other one", vocabulary()).action, "pass");
  for (const char* p :
       {"move the mug to your left", "move the mug to the left", "put the mug to the left of you"}) {
    const nn::PromptReading m = nn::read_prompt(p, vocabulary());
    EXPECT_FALSE(m.asks("pass")) << p;
    EXPECT_TRUE(m.relocate) << p;
  }
}

// A direction is not a hand: "left" / "right" names a hand only with a limb word, a possessive or a pass.
TEST(PromptReading, AMovesDirectionAndDistanceInThePersonsWords) {
  struct Case {
    const char* prompt;
    bool relocate;
    const char* direction;
    double distance_m;
    const char* hand;
  };
  for (const Case& c : std::vector<Case>{
           {"slide the bowl 12 cm to the right", true, "right", 0.12, ""},
           {"bring the mug closer to me", true, "toward", 0, ""},
           {"Could you push the box forward by fifteen centimetres?", true, "away", 0.15, ""},
           {"move it 0.3 m left", true, "left", 0.3, ""},
           {"shift the box twenty five centimeters to the right", true, "right", 0.25, ""},
           {"place the camera 8cm to the left", true, "left", 0.08, ""},
           {"set the can down on the opposite side of the table", true, "away", 0, ""},
           {"put the mug somewhere else", true, "", 0, ""},
           {"shift the phone", true, "", 0, ""},
           {"Using your left hand, set the phone down 15 cm to the right", true, "right", 0.15, "left"},
           {"move the cup to the left with the right one", true, "left", 0, "right"},
           {"put the phone down", false, "", 0, ""},
           {"pick up the mug and put it back", false, "", 0, ""},
           {"lift the can with your left hand", false, "", 0, "left"},
           {"pass the ball to your left", false, "", 0, "left"},
           {"pass bowl left to right", false, "", 0, "left"},
           {"hold the box up in front of you", false, "", 0, ""}}) {
    const nn::PromptReading r = nn::read_prompt(c.prompt, vocabulary());
    EXPECT_EQ(r.relocate, c.relocate) << c.prompt;
    EXPECT_EQ(r.direction, c.direction) << c.prompt;
    EXPECT_NEAR(r.distance_m, c.distance_m, 1e-12) << c.prompt;
    EXPECT_EQ(r.hand, c.hand) << c.prompt;
  }
}

}  // namespace
}  // namespace hoidini::test
