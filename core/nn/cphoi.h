// The CPHOI denoiser (spec 5): x_t and a condition -> x0_hat (normalised features).
//
//   frame tokens  = Linear(721 -> d)(concat(prefix, x_t)) + PE[0..frames)          (dropout in training)
//   memory tokens = [time (1), root transform (1), object points (N), text (L)] + type embeddings
//   x0_hat        = Linear(d -> 721)(TransformerDecoder(frame tokens, memory)[context_len:])
//
// The memory except the time token is constant for a job (object, root transform, text), so its
// per-layer keys and values are computed once (encode_condition -> CphoiMemory) and reused by
// every call; a call projects only the time token. A memory has one row per denoiser batch row:
// classifier-free guidance uses rows [cond..., uncond...] whose text features are zeroed before
// the text projection (spec 5.6), and training zeroes the text of randomly chosen rows the same way.
#pragma once

#include <array>
#include <memory>
#include <span>
#include <vector>

#include "nn/arena.h"
#include "nn/cphoi_config.h"
#include "nn/embeddings.h"
#include "nn/param_store.h"
#include "nn/pointnet2.h"
#include "nn/run_mode.h"
#include "nn/text_encoder.h"
#include "nn/transformer.h"

namespace hoidini::nn {

template <class T>
struct CphoiW {
  LinearW<T> pose_embedding;  // input_process.poseEmbedding
  LinearW<T> pose_final;      // output_process.poseFinal
  TimestepEmbedderW<T> embed_timestep;
  std::vector<DecoderLayerW<T>> layers;  // seqTransDecoder.layers.{i}
  LinearW<T> embed_text, embed_obj, init_tfm;
  View<T> time_type, init_tfm_type, points_type, text_type;
  PointNetW<T> object_encoder;
  CompactTextW<T> text_encoder;  // empty unless the config's text encoder is "compact"
};
template <class T>
CphoiW<T> bind_cphoi(const Binder<T>& b, const CphoiConfig& cfg);
ParamLayout cphoi_layout(const CphoiConfig& cfg);

// The condition of a batch of B samples.
template <class T>
struct CphoiCondition {
  CView<T> root_tfm;  // [B, 4, 4] world root transform of the first prefix frame (spec 3.4)
  CView<T> points;    // [B, N, 3] centred object surface points
  CView<T> normals;   // [B, N, 3] their face normals
  const PointNetGraph* graph = nullptr;  // sampling of these clouds
  TextEncoding<T> text;                  // [B, L, text_dim] + padding
};

// Which condition sample each memory row uses, and whether its text is zeroed.
struct MemoryRows {
  std::vector<int64_t> source;
  std::vector<uint8_t> text_null;
  int64_t size() const { return static_cast<int64_t>(source.size()); }
  static MemoryRows plain(int64_t batch);                               // row b = sample b
  static MemoryRows guided(int64_t batch);                              // rows [cond 0..B-1, uncond 0..B-1]
  static MemoryRows text_dropout(const std::vector<uint8_t>& dropped);  // training
};

template <class T>
struct CphoiMemory {
  MemoryRows rows;
  int64_t len = 0;           // constant tokens per row: 1 + N + L
  View<T> tokens;            // [rows, len, d]
  std::vector<uint8_t> pad;  // [rows, len]
  std::vector<View<T>> kv;   // per layer [rows * len, 2d]
  // Recorded for training (encode_condition with record = true).
  bool recorded = false;
  std::vector<View<T>> d_kv;  // per layer, accumulated by backward
  View<T> point_features;     // [B, N, pointnet out + nerf], input of embed_obj
  View<T> tfm_features;       // [B, 72], input of init_tfm
  TextEncoding<T> text;       // the condition's text features
  const PointNetGraph* graph = nullptr;
  std::shared_ptr<PointNetTape<T>> pointnet_tape;
};

// Everything one call's backward needs.
template <class T>
struct CphoiTape {
  int64_t rows = 0;
  View<T> x_in;         // [rows * frames, F]
  View<T> tok0;         // [rows * frames, d], input of layer 0
  View<uint8_t> keep0;  // dropout after the positional encoding
  bool dropout0 = false;
  TimestepTape<T> time;
  View<T> time_tok;              // [rows, d]
  std::vector<View<T>> time_kv;  // per layer [rows, 2d]
  std::vector<DecoderLayerTape<T>> layers;
  View<T> final_pred;  // [rows * pred_len, d], input of the output projection
};

template <class T>
class Cphoi {
 public:
  // params must outlive the model; grads (same layout) may be null when no training happens.
  Cphoi(const CphoiConfig& cfg, ParamStore<T>& params, GradStore<T>* grads = nullptr);

  const CphoiConfig& config() const { return cfg_; }
  const CphoiW<T>& weights() const { return w_; }
  // The model's own text encoder (null for "external" text features).
  TextEncoder<T>* text_encoder() { return text_.get(); }
  const TextEncoder<T>* text_encoder() const { return text_.get(); }

  // Builds the per-job memory in `arena` (keep it alive as long as the memory is used). In training
  // mode it updates PointNet++'s BatchNorm running statistics (one caller at a time).
  void encode_condition(CphoiMemory<T>& mem, const CphoiCondition<T>& cond, const MemoryRows& rows,
                        const RunMode& mode, Arena& arena, bool record) const;

  // One denoiser call on rows = mem.rows.size(): x_t [S, pred_len, F] and prefix [S, context_len, F]
  // for the S samples the rows refer to (row r reads sample mem.rows.source[r]), t [rows] ->
  // x0 [rows, pred_len, F]. With a tape (allocated in arena) backward can follow.
  void forward(View<T> x0, CView<T> x_t, CView<T> prefix, const int64_t* t, const CphoiMemory<T>& mem,
               const RunMode& mode, Arena& arena, CphoiTape<T>* tape) const;

  // d_x0 [rows, ...] -> d_xt [S, ...] (written when not empty; rows of one sample add up). With
  // param_grads the weight gradients are accumulated into the grads store and the memory's d_kv
  // (encode_condition must have recorded).
  void backward(View<T> d_xt, CView<T> d_x0, const CphoiMemory<T>& mem, const CphoiTape<T>& tape,
                bool param_grads, Arena& scratch) const;

  // After backward(param_grads = true): memory gradients -> type embeddings, projections,
  // PointNet++ and the compact text encoder.
  void backward_condition(const CphoiMemory<T>& mem, Arena& scratch) const;

 private:
  void check_memory(const CphoiMemory<T>& mem) const;

  CphoiConfig cfg_;
  TransformerDims dims_;
  CphoiW<T> w_;
  std::unique_ptr<CphoiW<T>> g_;
  std::vector<T> pe_;
  std::unique_ptr<CompactTextEncoder<T>> text_;
};

}  // namespace hoidini::nn
