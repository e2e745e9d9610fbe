// The CPHOI network's configuration (spec 5.1), stored with every model file.
#pragma once

#include <cstdint>
#include <string>

#include "nn/pointnet2.h"
#include "nn/text_encoder.h"
#include "nn/transformer.h"

namespace hoidini::nn {

struct CphoiConfig {
  int64_t latent_dim = 512, layers = 8, heads = 4, ff = 1024;
  int64_t n_feats = 721;  // per-frame features (spec 3.1)
  int64_t context_len = 15, pred_len = 100;
  int64_t n_points = 512;       // object surface points fed to PointNet++
  int64_t diffusion_steps = 8;  // T: the timestep token indexes the sinusoidal table at 0..T-1
  int64_t nerf_freqs = 10;      // frequencies of the xyz encoding concatenated to point features
  double dropout = 0.1;
  double cond_mask_prob = 0.1;  // training: probability that a sample's text is zeroed
  PointNetConfig pointnet;
  // "compact": CompactTextEncoder trained with the model (parameters under text_encoder.*);
  // "external": text features of dimension text_dim are supplied by the caller (e.g. DistilBERT, 768).
  std::string text_encoder = "compact";
  CompactTextConfig compact_text;
  int64_t text_dim = 768;

  int64_t frames() const { return context_len + pred_len; }
  int64_t text_feature_dim() const { return text_encoder == "compact" ? compact_text.dim : text_dim; }
  // Rows of the sinusoidal table in use: frame positions and timesteps (MDM allocates 5000; the
  // values of the rows in use do not depend on that).
  int64_t pe_rows() const;
  TransformerDims decoder_dims() const;
  void validate() const;

  // The reference implementation's network (8 x 512, DistilBERT text features).
  static CphoiConfig paper();

  // JSON of every field except the vocabulary, which is kept apart (model files store it under
  // its own metadata key).
  std::string to_json() const;
  static CphoiConfig from_json(const std::string& json);
};

}  // namespace hoidini::nn
