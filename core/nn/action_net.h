// The action classifier's network (the realism metrics of eval/action_classifier.h, after IMoS):
// a motion's per-frame features x [F, in] -> two per-frame layers, h = GELU(Linear(x)) twice [F, H]
// -> the mean of h over each of `segments` equal spans of the frames (frame f is in span
// f * segments / F), concatenated [segments * H] -> the embedding e = GELU(Linear(.)) [E] -> the
// logits Linear(e) [classes]. The spans keep the order of the phases (reach, act, release) that one
// mean over all frames would lose; any F >= segments is accepted, so a 115-frame result and a
// 200-frame training sequence meet the same network.
//
// Parameters are bound by name (frame1, frame2, embed, head: PyTorch nn.Linear keys), so the twin's
// state_dict loads as it is (tests/reference/twin_action_net.py). The backward follows core/nn's
// convention (linear.h): parameter gradients are accumulated into the store the caller zeroes.
#pragma once

#include <cstdint>
#include <string>

#include "nn/arena.h"
#include "nn/linear.h"

namespace hoidini::nn {

struct ActionNetConfig {
  int64_t in = 0, hidden = 128, embed = 64, classes = 8, segments = 4;

  void validate() const;  // throws Error naming the field
  std::string to_json() const;
  static ActionNetConfig from_json(const std::string& json);  // every key required
};

template <class T>
struct ActionNetW {
  LinearW<T> frame1, frame2, embed, head;
};

template <class T>
ActionNetW<T> bind_action_net(const Binder<T>& b, const ActionNetConfig& c);

// What the backward needs of one sequence's forward; views into the arena it was allocated from.
template <class T>
struct ActionNetTape {
  View<T> a1, h1, a2, h2;  // [F, H] pre-activations and activations of the two frame layers
  View<T> pooled;          // [segments * H]
  View<T> a3, embedding;   // [E]
  View<T> logits;          // [classes]
  static ActionNetTape alloc(Arena& arena, int64_t frames, const ActionNetConfig& c);
};

// x [F, in] with F >= c.segments; fills the tape (logits and embedding included).
template <class T>
void action_net_forward(CView<T> x, const ActionNetW<T>& w, const ActionNetConfig& c, ActionNetTape<T>& tape);

// Accumulates the parameter gradients of dlogits [classes] (and of dembedding [E] when not empty)
// into dw; `arena` holds the scratch, reset to where it was on return.
template <class T>
void action_net_backward(const ActionNetW<T>& dw, CView<T> dlogits, CView<T> dembedding, CView<T> x,
                         const ActionNetW<T>& w, const ActionNetConfig& c, const ActionNetTape<T>& tape,
                         Arena& arena);

// Softmax of logits [n] into probs [n] (in double, the largest logit subtracted); returns
// log(sum exp(logits)).
template <class T>
double softmax(const T* logits, int64_t n, T* probs);

// softmax() into probs [n]; returns -log probs[label] and, when dlogits is not null, writes
// (probs - onehot(label)) * scale there.
template <class T>
double softmax_cross_entropy(const T* logits, int64_t n, int64_t label, T* probs, T* dlogits = nullptr,
                             T scale = T(1));

}  // namespace hoidini::nn
