// Text encoders: prompts -> token embeddings [B, L, dim] + key padding mask [B, L].
//
// TextEncoder is the interface the denoiser uses. CompactTextEncoder is the small trainable
// encoder of the embedded profile, shaped like DistilBERT so that a DistilBERT encoder (a later
// issue) fits the same interface: word + position embeddings -> LayerNorm -> dropout -> post-norm
// transformer encoder layers. Its parameters live in the model's ParamStore under the binder's
// scope (e.g. text_encoder.embeddings.word_embeddings.weight, text_encoder.layers.0.linear1.weight).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "nn/arena.h"
#include "nn/param_store.h"
#include "nn/run_mode.h"
#include "nn/tensor.h"
#include "nn/transformer.h"

namespace hoidini::nn {

// Lowercase word tokenizer over bytes: ASCII letters are lowercased; words are maximal runs of
// [a-z0-9'] and non-ASCII bytes (so UTF-8 letters stay inside their word); every other non-space
// character is a token of its own; unknown pieces map to [UNK].
// Sequences are [CLS] pieces... [SEP], cut to max_len (keeping [CLS] and [SEP]) and padded with [PAD].
class WordTokenizer {
 public:
  static constexpr const char* kPad = "[PAD]";
  static constexpr const char* kUnk = "[UNK]";
  static constexpr const char* kCls = "[CLS]";
  static constexpr const char* kSep = "[SEP]";

  // The vocabulary must hold the four special tokens, each token once; ids are positions in the list.
  explicit WordTokenizer(std::vector<std::string> vocab);
  // One token per line (a trailing '\r' is dropped); errors name the file and line.
  static WordTokenizer from_file(const std::string& path);
  // [PAD], [UNK], [CLS], [SEP] (ids 0..3), then the pieces of the texts, most frequent first (ties
  // in byte order), at most max_size entries in all (max_size >= 4).
  static std::vector<std::string> build_vocab(const std::vector<std::string>& texts, size_t max_size);
  static std::vector<std::string> split(const std::string& text);  // lowercased pieces

  // max_len >= 2. Allocates only the returned vector.
  std::vector<int64_t> encode(const std::string& text, int64_t max_len) const;
  const std::vector<std::string>& vocab() const { return vocab_; }
  int64_t size() const { return static_cast<int64_t>(vocab_.size()); }
  int64_t pad_id() const { return pad_; }
  int64_t unk_id() const { return unk_; }
  int64_t cls_id() const { return cls_; }
  int64_t sep_id() const { return sep_; }

 private:
  int64_t lookup(std::string_view raw_piece) const;  // lowercases while it compares
  std::vector<std::string> vocab_;
  std::vector<std::pair<std::string, int64_t>> sorted_;  // by token bytes, for binary search
  int64_t pad_, unk_, cls_, sep_;
};

struct TokenBatch {
  int64_t batch = 0, len = 0;
  std::vector<int64_t> ids;  // [batch, len]
  std::vector<uint8_t> pad;  // [batch, len], 1 = padding
};
// Pads every prompt to the longest one of the batch (PyTorch tokenizers' padding=True).
TokenBatch tokenize(const WordTokenizer& tok, const std::vector<std::string>& prompts, int64_t max_len);

template <class T>
struct TextEncoding {
  View<T> tokens;            // [batch, len, dim]
  std::vector<uint8_t> pad;  // [batch, len], 1 = padding
  int64_t batch = 0, len = 0;
  // What the encoder that made this encoding needs for its backward (null when not recorded or
  // when the features came from elsewhere). Its views live in the arena given to encode.
  std::shared_ptr<const void> recording;
};

template <class T>
class TextEncoder {
 public:
  virtual ~TextEncoder() = default;
  virtual int64_t dim() const = 0;
  // Encodes the prompts (at least one) into `arena`; the output stays valid until the arena is reset
  // below this call. With record = true, what backward needs is kept in the arena too, under the
  // same lifetime, and referenced by the encoding's `recording`.
  virtual TextEncoding<T> encode(const std::vector<std::string>& prompts, const RunMode& mode, Arena& arena,
                                 bool record) const = 0;
  // Parameter gradients of a recorded encoding for dtokens [batch, len, dim] (every position,
  // padded ones included), accumulated into the gradient weights given at construction; frozen
  // encoders do nothing. The encoding's arena must not have been reset below its encode.
  virtual void backward(CView<T> dtokens, const TextEncoding<T>& encoding, Arena& scratch) const = 0;
};

struct CompactTextConfig {
  std::vector<std::string> vocab;  // with the special tokens
  // max_len counts [CLS] and [SEP]; it is the number of position embeddings.
  int64_t dim = 256, layers = 2, heads = 4, ff = 512, max_len = 32;
  double dropout = 0.1;  // after the embedding LayerNorm and inside every layer
  double ln_eps = 1e-5;  // every LayerNorm
  TransformerDims layer_dims() const { return {dim, heads, ff, dropout, ln_eps}; }
};

template <class T>
struct CompactTextW {
  View<T> word_embeddings, position_embeddings;  // [vocab, dim], [max_len, dim]
  LayerNormW<T> embeddings_norm;                 // embeddings.LayerNorm
  std::vector<EncoderLayerW<T>> layers;          // layers.{i}
};
template <class T>
CompactTextW<T> bind_compact_text(const Binder<T>& b, const CompactTextConfig& cfg);

template <class T>
class CompactTextEncoder final : public TextEncoder<T> {
 public:
  // grads (null: no training) is kept by pointer; it and the stores behind w and grads outlive the encoder.
  CompactTextEncoder(const CompactTextConfig& cfg, CompactTextW<T> w, const CompactTextW<T>* grads);
  int64_t dim() const override { return cfg_.dim; }
  TextEncoding<T> encode(const std::vector<std::string>& prompts, const RunMode& mode, Arena& arena,
                         bool record) const override;
  void backward(CView<T> dtokens, const TextEncoding<T>& encoding, Arena& scratch) const override;
  const WordTokenizer& tokenizer() const { return tokenizer_; }

 private:
  struct Recorded;
  CompactTextConfig cfg_;
  WordTokenizer tokenizer_;
  CompactTextW<T> w_;
  const CompactTextW<T>* grads_;
};

}  // namespace hoidini::nn
