#include "nn/action_net.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <utility>

#include "nn/activations.h"

namespace hoidini::nn {

namespace {

using json = nlohmann::json;

const std::pair<const char*, int64_t ActionNetConfig::*> kFields[] = {
    {"in", &ActionNetConfig::in},
    {"hidden", &ActionNetConfig::hidden},
    {"embed", &ActionNetConfig::embed},
    {"classes", &ActionNetConfig::classes},
    {"segments", &ActionNetConfig::segments}};

// The span of frames [begin, end) of segment s of F frames: frame f is in span f * S / F.
std::pair<int64_t, int64_t> span(int64_t s, int64_t S, int64_t F) {
  const auto first = [&](int64_t k) { return (k * F + S - 1) / S; };  // the least f with f * S / F >= k
  return {first(s), first(s + 1)};
}

}  // namespace

void ActionNetConfig::validate() const {
  for (const auto& [key, m] : kFields)
    HOI_CHECK(this->*m > 0, "action classifier config: '", key, "' must be > 0");
  HOI_CHECK(classes >= 2, "action classifier config: 'classes' must be >= 2");
}

std::string ActionNetConfig::to_json() const {
  json j = json::object();
  for (const auto& [key, m] : kFields) j[key] = this->*m;
  return j.dump();
}

ActionNetConfig ActionNetConfig::from_json(const std::string& s) {
  json j;
  try {
    j = json::parse(s);
  } catch (const json::exception& e) {
    HOI_FAIL("action classifier config is not valid JSON (", e.what(), ")");
  }
  HOI_CHECK(j.is_object(), "action classifier config is not a JSON object");
  ActionNetConfig c;
  for (const auto& [key, m] : kFields) {
    const auto it = j.find(key);
    HOI_CHECK(it != j.end() && it->is_number_integer(), "action classifier config: '", key,
              "' is missing or not an integer");
    c.*m = it->get<int64_t>();
  }
  c.validate();
  return c;
}

template <class T>
ActionNetW<T> bind_action_net(const Binder<T>& b, const ActionNetConfig& c) {
  return {bind_linear(b.scope("frame1"), c.in, c.hidden), bind_linear(b.scope("frame2"), c.hidden, c.hidden),
          bind_linear(b.scope("embed"), c.segments * c.hidden, c.embed),
          bind_linear(b.scope("head"), c.embed, c.classes)};
}

template <class T>
ActionNetTape<T> ActionNetTape<T>::alloc(Arena& arena, int64_t frames, const ActionNetConfig& c) {
  const int64_t H = c.hidden;
  ActionNetTape t;
  t.a1 = arena.alloc<T>({frames, H});
  t.h1 = arena.alloc<T>({frames, H});
  t.a2 = arena.alloc<T>({frames, H});
  t.h2 = arena.alloc<T>({frames, H});
  t.pooled = arena.alloc<T>({1, c.segments * H});
  t.a3 = arena.alloc<T>({1, c.embed});
  t.embedding = arena.alloc<T>({1, c.embed});
  t.logits = arena.alloc<T>({1, c.classes});
  return t;
}

template <class T>
void action_net_forward(CView<T> x, const ActionNetW<T>& w, const ActionNetConfig& c, ActionNetTape<T>& t) {
  const int64_t F = x.rows(), H = c.hidden, S = c.segments;
  HOI_CHECK(F >= S && x.cols() == c.in && t.a1.rows() == F, "action net: input ", x.shape.str(), " for ",
            c.in, " features and at least ", S, " frames, tape of ", t.a1.rows(), " frames");
  linear_forward<T>(t.a1, x, w.frame1);
  gelu_forward<T>(t.h1, t.a1);
  linear_forward<T>(t.a2, t.h1, w.frame2);
  gelu_forward<T>(t.h2, t.a2);
  std::fill_n(t.pooled.data, S * H, T(0));
  for (int64_t s = 0; s < S; ++s) {
    const auto [b, e] = span(s, S, F);
    T* p = t.pooled.data + s * H;
    for (int64_t f = b; f < e; ++f)
      for (int64_t k = 0; k < H; ++k) p[k] += t.h2.data[f * H + k];
    for (int64_t k = 0; k < H; ++k) p[k] /= T(e - b);
  }
  linear_forward<T>(t.a3, t.pooled, w.embed);
  gelu_forward<T>(t.embedding, t.a3);
  linear_forward<T>(t.logits, t.embedding, w.head);
}

template <class T>
void action_net_backward(const ActionNetW<T>& dw, CView<T> dlogits, CView<T> dembedding, CView<T> x,
                         const ActionNetW<T>& w, const ActionNetConfig& c, const ActionNetTape<T>& t,
                         Arena& arena) {
  const int64_t F = x.rows(), H = c.hidden, S = c.segments, E = c.embed;
  HOI_CHECK(
      t.a1.rows() == F && dlogits.numel() == c.classes && (dembedding.empty() || dembedding.numel() == E),
      "action net backward: input of ", F, " frames, tape of ", t.a1.rows(), ", dlogits of ", dlogits.numel(),
      " (", c.classes, " classes), dembedding of ", dembedding.numel(), " (", E, " or none)");
  const Arena::Mark mark = arena.mark();
  View<T> de = arena.alloc<T>({1, E}), dpooled = arena.alloc<T>({1, S * H});
  View<T> dh = arena.alloc<T>({F, H}), dh1 = arena.alloc<T>({F, H});
  linear_backward<T>(de, &dw.head, dlogits.reshape({1, c.classes}), t.embedding, w.head);
  if (!dembedding.empty())
    for (int64_t k = 0; k < E; ++k) de.data[k] += dembedding.data[k];
  gelu_backward<T>(de, de, t.a3);
  linear_backward<T>(dpooled, &dw.embed, de, t.pooled, w.embed);
  for (int64_t s = 0; s < S; ++s) {  // the mean's gradient spreads evenly over its span
    const auto [b, e] = span(s, S, F);
    const T* g = dpooled.data + s * H;
    for (int64_t f = b; f < e; ++f)
      for (int64_t k = 0; k < H; ++k) dh.data[f * H + k] = g[k] / T(e - b);
  }
  gelu_backward<T>(dh, dh, t.a2);
  linear_backward<T>(dh1, &dw.frame2, dh, t.h1, w.frame2);
  gelu_backward<T>(dh1, dh1, t.a1);
  linear_backward<T>(View<T>{}, &dw.frame1, dh1, x, w.frame1);
  arena.reset(mark);
}

template <class T>
double softmax(const T* logits, int64_t n, T* probs) {
  const T top = *std::max_element(logits, logits + n);
  double sum = 0;
  for (int64_t i = 0; i < n; ++i) sum += std::exp(double(logits[i] - top));
  for (int64_t i = 0; i < n; ++i) probs[i] = T(std::exp(double(logits[i] - top)) / sum);
  return double(top) + std::log(sum);
}

template <class T>
double softmax_cross_entropy(const T* logits, int64_t n, int64_t label, T* probs, T* dlogits, T scale) {
  HOI_CHECK(label >= 0 && label < n, "cross entropy: label ", label, " outside [0, ", n, ")");
  const double log_sum = softmax(logits, n, probs);
  if (dlogits)
    for (int64_t i = 0; i < n; ++i) dlogits[i] = (probs[i] - T(i == label ? 1 : 0)) * scale;
  return log_sum - double(logits[label]);
}

#define HOI_INSTANTIATE(T)                                                                    \
  template ActionNetW<T> bind_action_net<T>(const Binder<T>&, const ActionNetConfig&);        \
  template struct ActionNetTape<T>;                                                           \
  template void action_net_forward<T>(CView<T>, const ActionNetW<T>&, const ActionNetConfig&, \
                                      ActionNetTape<T>&);                                     \
  template void action_net_backward<T>(const ActionNetW<T>&, CView<T>, CView<T>, CView<T>,    \
                                       const ActionNetW<T>&, const ActionNetConfig&,          \
                                       const ActionNetTape<T>&, Arena&);                      \
  template double softmax<T>(const T*, int64_t, T*);                                          \
  template double softmax_cross_entropy<T>(const T*, int64_t, int64_t, T*, T*, T);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::nn
