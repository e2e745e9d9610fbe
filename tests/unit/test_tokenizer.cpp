// The word tokenizer: splitting, special tokens, truncation, unknown words, vocabulary files and
// build_vocab's ordering.
#include <gtest/gtest.h>

#include <fstream>

#include "nn/text_encoder.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using nn::WordTokenizer;
using Strings = std::vector<std::string>;
using Ids = std::vector<int64_t>;

const Strings kVocab = {"[PAD]", "[UNK]", "[CLS]", "[SEP]", "a",   "person",
                        "walks", ",",     ".",     "don't", "café"};

TEST(Tokenizer, Split) {
  EXPECT_EQ(WordTokenizer::split("A Person WALKS, then stops."),
            (Strings{"a", "person", "walks", ",", "then", "stops", "."}));
  EXPECT_EQ(WordTokenizer::split("  don't\tstop\n"), (Strings{"don't", "stop"}));
  EXPECT_EQ(WordTokenizer::split("x2-3(y)"), (Strings{"x2", "-", "3", "(", "y", ")"}));
  EXPECT_EQ(WordTokenizer::split("?!"), (Strings{"?", "!"}));
  // Non-ASCII bytes stay inside words and are not lowercased.
  EXPECT_EQ(WordTokenizer::split("CAFÉ's"), (Strings{"caf\xc3\x89's"}));
  EXPECT_EQ(WordTokenizer::split("[CLS]"), (Strings{"[", "cls", "]"}));
  EXPECT_TRUE(WordTokenizer::split(" \t\r\n").empty());
}

TEST(Tokenizer, EncodeAddsSpecialTokensAndMapsUnknowns) {
  const WordTokenizer tok(kVocab);
  EXPECT_EQ(tok.pad_id(), 0);
  EXPECT_EQ(tok.unk_id(), 1);
  EXPECT_EQ(tok.cls_id(), 2);
  EXPECT_EQ(tok.sep_id(), 3);
  EXPECT_EQ(tok.encode("A person walks.", 32), (Ids{2, 4, 5, 6, 8, 3}));
  EXPECT_EQ(tok.encode("A PERSON, DON'T run", 32), (Ids{2, 4, 5, 7, 9, 1, 3}));
  EXPECT_EQ(tok.encode("café", 32), (Ids{2, 10, 3}));
  EXPECT_EQ(tok.encode("", 32), (Ids{2, 3}));
  // Text spelling a special token is split like any other text.
  EXPECT_EQ(tok.encode("[SEP]", 32), (Ids{2, 1, 1, 1, 3}));
}

TEST(Tokenizer, SpecialTokensMayBeAnywhereInTheVocabulary) {
  const WordTokenizer tok({"walks", "[SEP]", "a", "[CLS]", "[UNK]", "[PAD]"});
  EXPECT_EQ(tok.pad_id(), 5);
  EXPECT_EQ(tok.encode("a walks b", 8), (Ids{3, 2, 0, 4, 1}));
}

TEST(Tokenizer, TruncationKeepsClsAndSep) {
  const WordTokenizer tok(kVocab);
  EXPECT_EQ(tok.encode("a person walks , a person walks", 5), (Ids{2, 4, 5, 6, 3}));
  EXPECT_EQ(tok.encode("a person", 4), (Ids{2, 4, 5, 3}));
  EXPECT_EQ(tok.encode("a person", 2), (Ids{2, 3}));
  EXPECT_THROW(tok.encode("a", 1), Error);
}

TEST(Tokenizer, BatchPadsToTheLongestPrompt) {
  const WordTokenizer tok(kVocab);
  const nn::TokenBatch tb = nn::tokenize(tok, {"a person", "walks", "a person walks , a person walks"}, 6);
  EXPECT_EQ(tb.batch, 3);
  EXPECT_EQ(tb.len, 6);
  EXPECT_EQ(tb.ids, (Ids{2, 4, 5, 3, 0, 0, 2, 6, 3, 0, 0, 0, 2, 4, 5, 6, 7, 3}));
  EXPECT_EQ(tb.pad, (std::vector<uint8_t>{0, 0, 0, 0, 1, 1, 0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 0}));
}

TEST(Tokenizer, VocabularyChecks) {
  EXPECT_THROW(WordTokenizer({"[PAD]", "[UNK]", "[CLS]"}), Error);
  EXPECT_THROW(WordTokenizer({"[PAD]", "[UNK]", "[CLS]", "[SEP]", "a", "a"}), Error);
  EXPECT_THROW(WordTokenizer({"[PAD]", "[UNK]", "[CLS]", "[SEP]", ""}), Error);
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = work_dir("tokenizer") + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string load_error(const std::string& path) {
  try {
    WordTokenizer::from_file(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Tokenizer, FromFile) {
  const auto tok = WordTokenizer::from_file(write_file("ok.txt", "[PAD]\r\n[UNK]\n[CLS]\n[SEP]\nwalks\na"));
  EXPECT_EQ(tok.vocab(), (Strings{"[PAD]", "[UNK]", "[CLS]", "[SEP]", "walks", "a"}));
  EXPECT_EQ(tok.encode("A walks", 8), (Ids{2, 5, 4, 3}));
}

TEST(Tokenizer, FromFileErrorsNameTheFileAndLine) {
  const auto repeat = write_file("repeat.txt", "[PAD]\n[UNK]\nwalks\n[CLS]\n[SEP]\nwalks\n");
  const std::string e1 = load_error(repeat);
  EXPECT_NE(e1.find(repeat + ":6"), std::string::npos) << e1;
  EXPECT_NE(e1.find("'walks' repeats " + repeat + ":3"), std::string::npos) << e1;

  const auto missing = write_file("missing.txt", "[PAD]\n[UNK]\n[SEP]\nwalks\n");
  const std::string e2 = load_error(missing);
  EXPECT_NE(e2.find(missing), std::string::npos) << e2;
  EXPECT_NE(e2.find("[CLS]"), std::string::npos) << e2;

  const auto empty = write_file("empty.txt", "[PAD]\n[UNK]\n\n[CLS]\n[SEP]\n");
  EXPECT_NE(load_error(empty).find(empty + ":3"), std::string::npos) << load_error(empty);

  EXPECT_NE(load_error(work_dir("tokenizer") + "/absent.txt").find("absent.txt"), std::string::npos);
}

TEST(Tokenizer, BuildVocabOrdersByCountThenBytes) {
  const Strings texts = {"b a c.", "A b!", "b, z"};
  // b: 3, a: 2, then the count-1 pieces in byte order: ! , . c z
  EXPECT_EQ(WordTokenizer::build_vocab(texts, 100),
            (Strings{"[PAD]", "[UNK]", "[CLS]", "[SEP]", "b", "a", "!", ",", ".", "c", "z"}));
  EXPECT_EQ(WordTokenizer::build_vocab(texts, 7),
            (Strings{"[PAD]", "[UNK]", "[CLS]", "[SEP]", "b", "a", "!"}));
  EXPECT_EQ(WordTokenizer::build_vocab(texts, 4), (Strings{"[PAD]", "[UNK]", "[CLS]", "[SEP]"}));
  EXPECT_EQ(WordTokenizer::build_vocab({}, 10), (Strings{"[PAD]", "[UNK]", "[CLS]", "[SEP]"}));
  EXPECT_THROW(WordTokenizer::build_vocab(texts, 3), Error);
  // The result is a valid vocabulary.
  EXPECT_EQ(WordTokenizer(WordTokenizer::build_vocab(texts, 100)).encode("c b q", 8), (Ids{2, 9, 4, 1, 3}));
}

}  // namespace
}  // namespace hoidini::test
