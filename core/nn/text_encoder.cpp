#include "nn/text_encoder.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <unordered_map>

#include "nn/dropout.h"
#include "nn/embeddings.h"
#include "nn/layer_norm.h"

namespace hoidini::nn {

namespace {

unsigned char lower(char c) {
  const auto u = static_cast<unsigned char>(c);
  return (u >= 'A' && u <= 'Z') ? static_cast<unsigned char>(u + ('a' - 'A')) : u;
}
bool is_space(unsigned char c) {
  return c == ' ' || (c >= '\t' && c <= '\r');
}
bool is_word(unsigned char c) {
  return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '\'' || c >= 0x80;
}

// Calls fn(piece) for each raw (not yet lowercased) piece of the text, stopping when fn returns false.
template <class Fn>
void for_each_piece(std::string_view text, Fn fn) {
  size_t i = 0;
  const size_t n = text.size();
  while (i < n) {
    const unsigned char c = lower(text[i]);
    if (is_space(c)) {
      ++i;
      continue;
    }
    size_t j = i + 1;
    if (is_word(c))
      while (j < n && is_word(lower(text[j]))) ++j;
    if (!fn(text.substr(i, j - i))) return;
    i = j;
  }
}

// Byte order of the token against the lowercased piece (std::string's order: unsigned bytes).
int compare_lowered(const std::string& token, std::string_view piece) {
  const size_t n = std::min(token.size(), piece.size());
  for (size_t i = 0; i < n; ++i) {
    const auto a = static_cast<unsigned char>(token[i]);
    const unsigned char b = lower(piece[i]);
    if (a != b) return a < b ? -1 : 1;
  }
  return token.size() < piece.size() ? -1 : (token.size() > piece.size() ? 1 : 0);
}

// Checks that every token is unique and the special tokens are present; `where(id)` names an
// entry's place in error messages, `origin` the vocabulary as a whole.
template <class Where>
void validate_vocab(const std::vector<std::string>& vocab, const std::string& origin, Where where) {
  std::unordered_map<std::string_view, size_t> first;
  first.reserve(vocab.size());
  for (size_t i = 0; i < vocab.size(); ++i) {
    HOI_CHECK(!vocab[i].empty(), where(i), ": empty token");
    const auto [it, inserted] = first.emplace(vocab[i], i);
    HOI_CHECK(inserted, where(i), ": token '", vocab[i], "' repeats ", where(it->second));
  }
  for (const char* s : {WordTokenizer::kPad, WordTokenizer::kUnk, WordTokenizer::kCls, WordTokenizer::kSep})
    HOI_CHECK(first.count(s), origin, ": the special token ", s, " is missing");
}

}  // namespace

WordTokenizer::WordTokenizer(std::vector<std::string> vocab) : vocab_(std::move(vocab)) {
  validate_vocab(vocab_, "vocabulary", [](size_t i) { return "vocabulary id " + std::to_string(i); });
  sorted_.reserve(vocab_.size());
  for (size_t i = 0; i < vocab_.size(); ++i) sorted_.emplace_back(vocab_[i], static_cast<int64_t>(i));
  std::sort(sorted_.begin(), sorted_.end());
  auto id = [this](const char* s) {
    return std::lower_bound(sorted_.begin(), sorted_.end(), std::pair<std::string, int64_t>(s, -1))->second;
  };
  pad_ = id(kPad);
  unk_ = id(kUnk);
  cls_ = id(kCls);
  sep_ = id(kSep);
}

WordTokenizer WordTokenizer::from_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  HOI_CHECK(in, "cannot open the vocabulary file ", path);
  std::vector<std::string> vocab;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    vocab.push_back(std::move(line));
  }
  // Checked here so that errors name lines of the file; the constructor's checks then pass.
  validate_vocab(vocab, path, [&path](size_t i) { return path + ":" + std::to_string(i + 1); });
  return WordTokenizer(std::move(vocab));
}

std::vector<std::string> WordTokenizer::build_vocab(const std::vector<std::string>& texts, size_t max_size) {
  HOI_CHECK(max_size >= 4, "build_vocab: max_size ", max_size, " leaves no room for the 4 special tokens");
  std::unordered_map<std::string, int64_t> counts;
  for (const auto& t : texts)
    for (auto& p : split(t)) ++counts[std::move(p)];
  std::vector<std::pair<std::string, int64_t>> by_count(counts.begin(), counts.end());
  std::sort(by_count.begin(), by_count.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
  std::vector<std::string> vocab = {kPad, kUnk, kCls, kSep};
  for (auto& [piece, count] : by_count) {
    if (vocab.size() >= max_size) break;
    vocab.push_back(std::move(piece));
  }
  return vocab;
}

std::vector<std::string> WordTokenizer::split(const std::string& text) {
  std::vector<std::string> out;
  for_each_piece(text, [&out](std::string_view p) {
    std::string& s = out.emplace_back(p);
    for (char& c : s) c = static_cast<char>(lower(c));
    return true;
  });
  return out;
}

int64_t WordTokenizer::lookup(std::string_view raw_piece) const {
  const auto it =
      std::lower_bound(sorted_.begin(), sorted_.end(), raw_piece,
                       [](const auto& e, std::string_view p) { return compare_lowered(e.first, p) < 0; });
  return (it != sorted_.end() && compare_lowered(it->first, raw_piece) == 0) ? it->second : unk_;
}

std::vector<int64_t> WordTokenizer::encode(const std::string& text, int64_t max_len) const {
  HOI_CHECK(max_len >= 2, "tokenizer: max_len ", max_len, " cannot hold [CLS] and [SEP]");
  std::vector<int64_t> ids;
  ids.reserve(static_cast<size_t>(std::min<int64_t>(max_len, static_cast<int64_t>(text.size()) + 2)));
  ids.push_back(cls_);
  const size_t room = static_cast<size_t>(max_len - 1);  // [CLS] and the pieces, before [SEP]
  for_each_piece(text, [&](std::string_view p) {
    if (ids.size() >= room) return false;
    ids.push_back(lookup(p));
    return true;
  });
  ids.push_back(sep_);
  return ids;
}

TokenBatch tokenize(const WordTokenizer& tok, const std::vector<std::string>& prompts, int64_t max_len) {
  std::vector<std::vector<int64_t>> seqs;
  seqs.reserve(prompts.size());
  TokenBatch tb;
  tb.batch = static_cast<int64_t>(prompts.size());
  for (const auto& p : prompts) {
    seqs.push_back(tok.encode(p, max_len));
    tb.len = std::max(tb.len, static_cast<int64_t>(seqs.back().size()));
  }
  tb.ids.assign(static_cast<size_t>(tb.batch * tb.len), tok.pad_id());
  tb.pad.assign(tb.ids.size(), 1);
  for (int64_t b = 0; b < tb.batch; ++b) {
    const auto& s = seqs[b];
    std::copy(s.begin(), s.end(), tb.ids.begin() + b * tb.len);
    std::fill_n(tb.pad.begin() + b * tb.len, s.size(), uint8_t{0});
  }
  return tb;
}

// ---- CompactTextEncoder ---------------------------------------------------------------------------

namespace {
// Dropout sites: the embedding dropout, then one per layer (each layer mixes in its own sub-sites).
constexpr uint64_t kEmbeddingDropout = 1;
constexpr uint64_t kFirstLayer = 2;
}  // namespace

template <class T>
CompactTextW<T> bind_compact_text(const Binder<T>& b, const CompactTextConfig& cfg) {
  const Binder<T> e = b.scope("embeddings");
  CompactTextW<T> w;
  w.word_embeddings = e.param("word_embeddings.weight", {static_cast<int64_t>(cfg.vocab.size()), cfg.dim});
  w.position_embeddings = e.param("position_embeddings.weight", {cfg.max_len, cfg.dim});
  w.embeddings_norm = bind_layer_norm(e.scope("LayerNorm"), cfg.dim, cfg.ln_eps);
  for (int64_t i = 0; i < cfg.layers; ++i)
    w.layers.push_back(bind_encoder_layer(b.scope("layers." + std::to_string(i)), cfg.layer_dims()));
  return w;
}

// The tapes of a recorded encode; views into the arena that encode was given. `owner` ties the
// recording to the encoder that made it.
template <class T>
struct CompactTextEncoder<T>::Recorded {
  const CompactTextEncoder* owner = nullptr;
  TokenBatch tokens;
  View<T> emb_sum, mean, rstd;  // word + position embeddings and the LayerNorm statistics
  View<uint8_t> keep;           // embedding dropout mask (training with dropout only)
  View<T> x0;                   // the first layer's input
  std::vector<EncoderLayerTape<T>> layers;
};

template <class T>
CompactTextEncoder<T>::CompactTextEncoder(const CompactTextConfig& cfg, CompactTextW<T> w,
                                          const CompactTextW<T>* grads)
    : cfg_(cfg), tokenizer_(cfg.vocab), w_(std::move(w)), grads_(grads) {
  HOI_CHECK(cfg_.max_len >= 2 && cfg_.dim > 0 && cfg_.heads > 0 && cfg_.dim % cfg_.heads == 0,
            "compact text encoder: bad config (dim ", cfg_.dim, ", heads ", cfg_.heads, ", max_len ",
            cfg_.max_len, ")");
  check_shape(w_.word_embeddings.shape, {tokenizer_.size(), cfg_.dim}, "text encoder word embeddings");
  check_shape(w_.position_embeddings.shape, {cfg_.max_len, cfg_.dim}, "text encoder position embeddings");
  HOI_CHECK(static_cast<int64_t>(w_.layers.size()) == cfg_.layers, "compact text encoder: ", w_.layers.size(),
            " layers bound, config has ", cfg_.layers);
  HOI_CHECK(!grads_ || grads_->layers.size() == w_.layers.size(),
            "compact text encoder: gradient layers differ");
}

template <class T>
TextEncoding<T> CompactTextEncoder<T>::encode(const std::vector<std::string>& prompts, const RunMode& mode,
                                              Arena& arena, bool record) const {
  HOI_CHECK(!prompts.empty(), "text encoder: no prompts");
  TokenBatch tb = tokenize(tokenizer_, prompts, cfg_.max_len);
  const int64_t B = tb.batch, L = tb.len, M = B * L, d = cfg_.dim;
  const TransformerDims td = cfg_.layer_dims();

  TextEncoding<T> out;
  out.batch = B;
  out.len = L;
  out.pad = tb.pad;
  out.tokens = arena.alloc<T>({B, L, d});
  // Without recording, everything but the output is released when encode returns.
  const Arena::Mark start = arena.mark();

  View<T> emb_sum = arena.alloc<T>({M, d});
  embedding_forward<T>(emb_sum, tb.ids.data(), w_.word_embeddings);
  for (int64_t r = 0; r < M; ++r) {
    const T* pos = w_.position_embeddings.data + (r % L) * d;
    T* row = emb_sum.data + r * d;
    for (int64_t c = 0; c < d; ++c) row[c] += pos[c];
  }
  View<T> mean = arena.alloc<T>({M}), rstd = arena.alloc<T>({M}), x0 = arena.alloc<T>({M, d});
  layer_norm_forward<T>(x0, mean, rstd, emb_sum, w_.embeddings_norm);
  const bool drop = mode.training && cfg_.dropout > 0.0;
  View<uint8_t> keep;
  if (drop) {
    keep = arena.alloc<uint8_t>({M, d});
    dropout_forward<T>(x0, keep, x0, cfg_.dropout, mode.key(kEmbeddingDropout));
  }

  std::vector<EncoderLayerTape<T>> tapes;
  tapes.reserve(w_.layers.size());
  CView<T> x = x0;
  for (size_t i = 0; i < w_.layers.size(); ++i) {
    tapes.push_back(EncoderLayerTape<T>::alloc(arena, B, L, td, mode.training));
    encoder_layer_forward<T>(x, tb.pad.data(), w_.layers[i], td, B, mode.sub(kFirstLayer + i), tapes.back());
    x = tapes.back().out();
  }
  std::memcpy(out.tokens.data, x.data, sizeof(T) * static_cast<size_t>(M * d));

  if (record) {
    out.recording = std::make_shared<const Recorded>(
        Recorded{this, std::move(tb), emb_sum, mean, rstd, keep, x0, std::move(tapes)});
  } else {
    arena.reset(start);
  }
  return out;
}

template <class T>
void CompactTextEncoder<T>::backward(CView<T> dtokens, const TextEncoding<T>& encoding,
                                     Arena& scratch) const {
  HOI_CHECK(encoding.recording, "text encoder backward: the encoding was not recorded");
  const Recorded& r = *static_cast<const Recorded*>(encoding.recording.get());
  HOI_CHECK(r.owner == this, "text encoder backward: the encoding was recorded by another encoder");
  if (!grads_) return;
  const int64_t B = r.tokens.batch, L = r.tokens.len, M = B * L, d = cfg_.dim;
  HOI_CHECK(dtokens.numel() == M * d, "text encoder backward: gradient ", dtokens.shape.str(),
            " for tokens [", B, ", ", L, ", ", d, "]");
  const TransformerDims td = cfg_.layer_dims();
  const uint8_t* pad = r.tokens.pad.data();
  ArenaScope scope(scratch);
  // Two buffers in turn: each layer's input gradient is the next one down's output gradient.
  View<T> buf[2] = {scratch.alloc<T>({M, d}), scratch.alloc<T>({M, d})};
  CView<T> g = dtokens.reshape({M, d});
  for (size_t i = w_.layers.size(); i-- > 0;) {
    View<T> dx = buf[i % 2];
    CView<T> x = i == 0 ? CView<T>(r.x0) : CView<T>(r.layers[i - 1].out());
    encoder_layer_backward<T>(dx, &grads_->layers[i], g, x, pad, w_.layers[i], td, B, r.layers[i], scratch);
    g = dx;
  }
  View<T> de = buf[1];  // free: the last layer backward (i = 0) wrote buf[0]
  if (r.keep.empty()) {
    std::memcpy(de.data, g.data, sizeof(T) * static_cast<size_t>(M * d));
  } else {
    dropout_backward<T>(de, g, r.keep, cfg_.dropout);
  }
  layer_norm_backward<T>(de, &grads_->embeddings_norm, de, r.emb_sum, r.mean, r.rstd, w_.embeddings_norm);
  embedding_backward<T>(grads_->word_embeddings, de, r.tokens.ids.data());
  T* dpos = grads_->position_embeddings.data;
  for (int64_t row = 0; row < M; ++row) {
    const T* gr = de.data + row * d;
    T* p = dpos + (row % L) * d;
    for (int64_t c = 0; c < d; ++c) p[c] += gr[c];
  }
}

#define HOI_INSTANTIATE(T)                                                                   \
  template CompactTextW<T> bind_compact_text<T>(const Binder<T>&, const CompactTextConfig&); \
  template class CompactTextEncoder<T>;
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::nn
