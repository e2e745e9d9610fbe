#include "nn/cphoi.h"

#include <algorithm>
#include <cstring>

#include "nn/dropout.h"

namespace hoidini::nn {

namespace {

// Dropout site of the frame tokens; decoder layer i uses site kLayerSite + i.
constexpr uint64_t kTokenDropSite = 1;
constexpr uint64_t kLayerSite = 100;

template <class T>
void copy_rows(T* dst, const T* src, int64_t n) {
  std::memcpy(dst, src, sizeof(T) * n);
}

template <class T>
void add_into(T* dst, const T* src, int64_t n) {
  for (int64_t i = 0; i < n; ++i) dst[i] += src[i];
}

// The key/value segments one layer attends to: [time token, constant memory].
template <class T>
std::array<KVSegment<T>, 2> layer_segments(const T* time_kv, const CphoiMemory<T>& mem, int64_t layer,
                                           int64_t d) {
  const T* kv = mem.kv[layer].data;
  return {KVSegment<T>{time_kv, time_kv + d, 1, 2 * d, 2 * d, nullptr},
          KVSegment<T>{kv, kv + d, mem.len, 2 * d, mem.len * 2 * d, mem.pad.data()}};
}

}  // namespace

MemoryRows MemoryRows::plain(int64_t batch) {
  MemoryRows r;
  for (int64_t b = 0; b < batch; ++b) r.source.push_back(b);
  r.text_null.assign(batch, 0);
  return r;
}

MemoryRows MemoryRows::guided(int64_t batch) {
  MemoryRows r;
  for (int64_t k = 0; k < 2; ++k)
    for (int64_t b = 0; b < batch; ++b) {
      r.source.push_back(b);
      r.text_null.push_back(static_cast<uint8_t>(k));
    }
  return r;
}

MemoryRows MemoryRows::text_dropout(const std::vector<uint8_t>& dropped) {
  MemoryRows r = plain(static_cast<int64_t>(dropped.size()));
  r.text_null = dropped;
  return r;
}

template <class T>
CphoiW<T> bind_cphoi(const Binder<T>& b, const CphoiConfig& cfg) {
  cfg.validate();
  const int64_t d = cfg.latent_dim;
  const TransformerDims dims = cfg.decoder_dims();
  CphoiW<T> w;
  w.pose_embedding = bind_linear(b.scope("input_process.poseEmbedding"), cfg.n_feats, d);
  w.pose_final = bind_linear(b.scope("output_process.poseFinal"), d, cfg.n_feats);
  w.embed_timestep = bind_timestep_embedder(b.scope("embed_timestep"), d);
  for (int64_t i = 0; i < cfg.layers; ++i)
    w.layers.push_back(bind_decoder_layer(b.scope("seqTransDecoder.layers." + std::to_string(i)), dims));
  w.embed_text = bind_linear(b.scope("embed_text"), cfg.text_feature_dim(), d);
  w.embed_obj = bind_linear(b.scope("embed_obj"), cfg.pointnet.out_dim + nerf_dim(cfg.nerf_freqs), d);
  w.init_tfm = bind_linear(b.scope("init_tfm_encoder.linear"), kRootTransformFeatures, d);
  w.time_type = b.param("time_type_embedding", {d});
  w.init_tfm_type = b.param("init_tfm_type_embedding", {d});
  w.points_type = b.param("points_type_embedding", {d});
  w.text_type = b.param("text_type_embedding", {d});
  w.object_encoder = bind_pointnet(b.scope("object_encoder"), cfg.pointnet);
  if (cfg.text_encoder == "compact")
    w.text_encoder = bind_compact_text(b.scope("text_encoder"), cfg.compact_text);
  return w;
}

ParamLayout cphoi_layout(const CphoiConfig& cfg) {
  ParamLayout layout;
  bind_cphoi(Binder<float>(&layout), cfg);
  return layout;
}

template <class T>
Cphoi<T>::Cphoi(const CphoiConfig& cfg, ParamStore<T>& params, GradStore<T>* grads)
    : cfg_(cfg),
      dims_(cfg.decoder_dims()),
      w_(bind_cphoi(Binder<T>(&params), cfg)),
      pe_(sinusoidal_table<T>(cfg.pe_rows(), cfg.latent_dim)) {
  if (grads) {
    HOI_CHECK(grads->layout() == params.layout(),
              "CPHOI: gradient store layout differs from the parameters'");
    g_ = std::make_unique<CphoiW<T>>(bind_cphoi(Binder<T>(grads), cfg));
  }
  if (cfg.text_encoder == "compact")
    text_ = std::make_unique<CompactTextEncoder<T>>(cfg.compact_text, w_.text_encoder,
                                                    g_ ? &g_->text_encoder : nullptr);
}

template <class T>
void Cphoi<T>::check_memory(const CphoiMemory<T>& mem) const {
  HOI_CHECK(mem.kv.size() == w_.layers.size() && mem.tokens.shape.rank == 3 &&
                mem.tokens.shape[2] == cfg_.latent_dim && mem.tokens.shape[0] == mem.rows.size() &&
                mem.tokens.shape[1] == mem.len,
            "CPHOI: the memory was not built by a model of this config");
}

template <class T>
void Cphoi<T>::encode_condition(CphoiMemory<T>& mem, const CphoiCondition<T>& cond, const MemoryRows& rows,
                                const RunMode& mode, Arena& arena, bool record) const {
  const int64_t d = cfg_.latent_dim, n = cfg_.n_points, B = cond.points.shape[0];
  const int64_t L = cond.text.len, dt = cfg_.text_feature_dim(), R = rows.size();
  const int64_t pn_dim = cfg_.pointnet.out_dim, feat_dim = pn_dim + nerf_dim(cfg_.nerf_freqs);
  check_shape(cond.points.shape, Shape{B, n, 3}, "CPHOI condition points");
  check_shape(cond.normals.shape, Shape{B, n, 3}, "CPHOI condition normals");
  check_shape(cond.root_tfm.shape, Shape{B, 4, 4}, "CPHOI condition root transform");
  check_shape(cond.text.tokens.shape, Shape{B, L, dt}, "CPHOI condition text features");
  HOI_CHECK(static_cast<int64_t>(cond.text.pad.size()) == B * L, "CPHOI condition: text padding mask has ",
            cond.text.pad.size(), " entries for ", B, " x ", L, " tokens");
  HOI_CHECK(cond.graph && cond.graph->batch == B && cond.graph->n0 == n,
            "CPHOI condition: point graph missing or for other clouds");
  HOI_CHECK(static_cast<int64_t>(rows.text_null.size()) == R && R > 0, "CPHOI memory rows: inconsistent");
  for (int64_t s : rows.source) HOI_CHECK(s >= 0 && s < B, "CPHOI memory rows: sample ", s, " out of ", B);

  // Object point tokens: PointNet++ features ++ NeRF(xyz) -> embed_obj -> + type.
  View<T> pn_out = arena.alloc<T>({B, n, pn_dim});
  std::shared_ptr<PointNetTape<T>> pn_tape = record ? std::make_shared<PointNetTape<T>>() : nullptr;
  pointnet_forward<T>(pn_out, cond.points, cond.normals, *cond.graph, w_.object_encoder, cfg_.pointnet, mode,
                      arena, pn_tape.get());
  View<T> feat = arena.alloc<T>({B * n, feat_dim});
  View<T> nerf = arena.alloc<T>({B * n, nerf_dim(cfg_.nerf_freqs)});
  nerf_forward<T>(nerf, cond.points.reshape({B * n, 3}), cfg_.nerf_freqs);
  for (int64_t i = 0; i < B * n; ++i) {
    copy_rows(feat.data + i * feat_dim, pn_out.data + i * pn_dim, pn_dim);
    copy_rows(feat.data + i * feat_dim + pn_dim, nerf.data + i * nerf.cols(), nerf.cols());
  }
  View<T> pts = arena.alloc<T>({B * n, d});
  linear_forward<T>(pts, feat, w_.embed_obj);
  add_row_vector<T>(pts, w_.points_type);

  // Root transform token.
  View<T> tfm_feat = arena.alloc<T>({B, kRootTransformFeatures});
  root_transform_features<T>(tfm_feat, cond.root_tfm);
  View<T> tfm = arena.alloc<T>({B, d});
  linear_forward<T>(tfm, tfm_feat, w_.init_tfm);
  add_row_vector<T>(tfm, w_.init_tfm_type);

  // Text tokens; a zeroed text gives embed_text.bias + type for every token.
  View<T> txt = arena.alloc<T>({std::max<int64_t>(B * L, 1), d});
  if (L > 0) {
    linear_forward<T>(txt.row_block(0, B * L), cond.text.tokens.reshape({B * L, dt}), w_.embed_text);
    add_row_vector<T>(txt.row_block(0, B * L), w_.text_type);
  }
  std::vector<T> null_tok(d);
  for (int64_t c = 0; c < d; ++c) null_tok[c] = w_.embed_text.bias.data[c] + w_.text_type.data[c];

  mem.rows = rows;
  mem.len = 1 + n + L;
  mem.tokens = arena.alloc<T>({R, mem.len, d});
  mem.pad.assign(R * mem.len, 0);
  for (int64_t r = 0; r < R; ++r) {
    const int64_t s = rows.source[r];
    T* row = mem.tokens.data + r * mem.len * d;
    copy_rows(row, tfm.data + s * d, d);
    copy_rows(row + d, pts.data + s * n * d, n * d);
    for (int64_t j = 0; j < L; ++j) {
      copy_rows(row + (1 + n + j) * d, rows.text_null[r] ? null_tok.data() : txt.data + (s * L + j) * d, d);
      mem.pad[r * mem.len + 1 + n + j] = cond.text.pad[s * L + j];
    }
  }
  mem.kv.clear();
  for (const auto& layer : w_.layers) {
    mem.kv.push_back(arena.alloc<T>({R * mem.len, 2 * d}));
    project_kv_forward<T>(mem.kv.back(), mem.tokens.reshape({R * mem.len, d}), layer.multihead_attn);
  }
  mem.recorded = record;
  mem.d_kv.clear();
  if (record) {
    for (size_t l = 0; l < w_.layers.size(); ++l) mem.d_kv.push_back(arena.zeros<T>({R * mem.len, 2 * d}));
    mem.point_features = feat;
    mem.tfm_features = tfm_feat;
    mem.text = cond.text;
    mem.graph = cond.graph;
    mem.pointnet_tape = pn_tape;
  }
}

template <class T>
void Cphoi<T>::forward(View<T> x0, CView<T> x_t, CView<T> prefix, const int64_t* t, const CphoiMemory<T>& mem,
                       const RunMode& mode, Arena& arena, CphoiTape<T>* tape) const {
  const int64_t R = mem.rows.size(), F = cfg_.n_feats, C = cfg_.context_len, P = cfg_.pred_len;
  const int64_t fr = cfg_.frames(), d = cfg_.latent_dim, S = x_t.shape[0];
  check_memory(mem);
  check_shape(x_t.shape, Shape{S, P, F}, "CPHOI x_t");
  check_shape(prefix.shape, Shape{S, C, F}, "CPHOI prefix");
  check_shape(x0.shape, Shape{R, P, F}, "CPHOI x0 output");
  for (int64_t s : mem.rows.source)
    HOI_CHECK(s < S, "CPHOI: memory row of sample ", s, " but x_t has ", S, " samples");
  for (int64_t r = 0; r < R; ++r)
    HOI_CHECK(t[r] >= 0 && t[r] < cfg_.diffusion_steps, "CPHOI: timestep ", t[r], " outside [0, ",
              cfg_.diffusion_steps, ")");
  const Arena::Mark mark = arena.mark();

  // Frame tokens.
  View<T> x_in = arena.alloc<T>({R * fr, F});
  for (int64_t r = 0; r < R; ++r) {
    const int64_t s = mem.rows.source[r];
    copy_rows(x_in.data + r * fr * F, prefix.data + s * C * F, C * F);
    copy_rows(x_in.data + (r * fr + C) * F, x_t.data + s * P * F, P * F);
  }
  View<T> tok = arena.alloc<T>({R * fr, d});
  linear_forward<T>(tok, x_in, w_.pose_embedding);
  for (int64_t r = 0; r < R; ++r) add_into(tok.data + r * fr * d, pe_.data(), fr * d);
  const bool drop0 = mode.training && cfg_.dropout > 0;
  View<uint8_t> keep0;
  if (drop0) {
    keep0 = arena.alloc<uint8_t>(tok.shape);
    dropout_forward<T>(tok, keep0, tok, cfg_.dropout, mode.key(kTokenDropSite));
  }

  // Time token and its per-layer keys/values.
  TimestepTape<T> tt{arena.alloc<T>({R, d}), arena.alloc<T>({R, d}), arena.alloc<T>({R, d})};
  View<T> time_tok = arena.alloc<T>({R, d});
  timestep_embedder_forward<T>(time_tok, t, pe_, w_.embed_timestep, tt);
  add_row_vector<T>(time_tok, w_.time_type);
  std::vector<View<T>> time_kv;
  for (const auto& layer : w_.layers) {
    time_kv.push_back(arena.alloc<T>({R, 2 * d}));
    project_kv_forward<T>(time_kv.back(), time_tok, layer.multihead_attn);
  }

  // Decoder: with a tape every layer's activations stay in the arena; without one, each layer's
  // tape is released as soon as its output is copied out (two ping-pong buffers).
  std::array<View<T>, 2> ping;
  if (!tape) ping = {arena.alloc<T>({R * fr, d}), arena.alloc<T>({R * fr, d})};
  CView<T> cur = tok;
  std::vector<DecoderLayerTape<T>> layer_tapes;
  for (size_t l = 0; l < w_.layers.size(); ++l) {
    const auto segs = layer_segments<T>(time_kv[l].data, mem, static_cast<int64_t>(l), d);
    const Arena::Mark layer_mark = arena.mark();
    auto lt = DecoderLayerTape<T>::alloc(arena, R, fr, 1 + mem.len, dims_, mode.training);
    decoder_layer_forward<T>(cur, segs, w_.layers[l], dims_, R, mode.sub(kLayerSite + l), lt);
    if (tape) {
      layer_tapes.push_back(lt);
      cur = lt.out();
    } else {
      copy_rows(ping[l % 2].data, lt.out().data, R * fr * d);
      arena.reset(layer_mark);
      cur = ping[l % 2];
    }
  }

  // Output head on the predicted frames.
  View<T> final_pred = arena.alloc<T>({R * P, d});
  for (int64_t r = 0; r < R; ++r) copy_rows(final_pred.data + r * P * d, cur.data + (r * fr + C) * d, P * d);
  linear_forward<T>(x0.reshape({R * P, F}), final_pred, w_.pose_final);

  if (tape) {
    *tape = CphoiTape<T>{
        R, x_in, tok, keep0, drop0, tt, time_tok, std::move(time_kv), std::move(layer_tapes), final_pred};
  } else {
    arena.reset(mark);
  }
}

template <class T>
void Cphoi<T>::backward(View<T> d_xt, CView<T> d_x0, const CphoiMemory<T>& mem, const CphoiTape<T>& tape,
                        bool param_grads, Arena& scratch) const {
  const int64_t R = tape.rows, F = cfg_.n_feats, C = cfg_.context_len, P = cfg_.pred_len;
  const int64_t fr = cfg_.frames(), d = cfg_.latent_dim;
  HOI_CHECK(!param_grads || (g_ && mem.recorded),
            "CPHOI backward: parameter gradients need a gradient store and a recorded memory");
  check_memory(mem);
  HOI_CHECK(R == mem.rows.size() && tape.layers.size() == w_.layers.size() &&
                tape.layers[0].cross_attn.probs.shape[3] == 1 + mem.len,
            "CPHOI backward: the tape was not recorded by this model on this memory");
  check_shape(d_x0.shape, Shape{R, P, F}, "CPHOI d_x0");
  const CphoiW<T>* g = param_grads ? g_.get() : nullptr;
  ArenaScope scope(scratch);

  View<T> d_pred = scratch.alloc<T>({R * P, d});
  linear_backward<T>(d_pred, g ? &g->pose_final : nullptr, d_x0.reshape({R * P, F}), tape.final_pred,
                     w_.pose_final);
  View<T> d_out = scratch.zeros<T>({R * fr, d});
  for (int64_t r = 0; r < R; ++r) copy_rows(d_out.data + (r * fr + C) * d, d_pred.data + r * P * d, P * d);

  View<T> d_in = scratch.alloc<T>({R * fr, d});
  View<T> d_time_tok = param_grads ? scratch.zeros<T>({R, d}) : View<T>{};
  View<T> d_time_kv = param_grads ? scratch.alloc<T>({R, 2 * d}) : View<T>{};
  View<T> d_mem_kv = param_grads ? scratch.alloc<T>({R * mem.len, 2 * d}) : View<T>{};
  for (int64_t l = static_cast<int64_t>(w_.layers.size()) - 1; l >= 0; --l) {
    const auto segs = layer_segments<T>(tape.time_kv[l].data, mem, l, d);
    CView<T> x_l = l == 0 ? CView<T>(tape.tok0) : CView<T>(tape.layers[l - 1].out());
    std::array<KVSegmentGrad<T>, 2> dsegs{};
    if (param_grads) {
      dsegs[0] = {d_time_kv.data, d_time_kv.data + d};
      dsegs[1] = {d_mem_kv.data, d_mem_kv.data + d};
    }
    decoder_layer_backward<T>(
        d_in, g ? &g->layers[l] : nullptr,
        param_grads ? std::span<const KVSegmentGrad<T>>(dsegs) : std::span<const KVSegmentGrad<T>>{}, d_out,
        x_l, segs, w_.layers[l], dims_, R, tape.layers[l], scratch);
    if (param_grads) {
      project_kv_backward<T>(d_time_tok, &g->layers[l].multihead_attn, d_time_kv, tape.time_tok,
                             w_.layers[l].multihead_attn, /*accumulate_dm=*/true);
      add_into(mem.d_kv[l].data, d_mem_kv.data, d_mem_kv.numel());
    }
    std::swap(d_out, d_in);
  }
  // d_out now holds the gradient of the frame tokens (after the positional encoding).
  if (tape.dropout0) dropout_backward<T>(d_out, d_out, tape.keep0, cfg_.dropout);
  if (!d_xt.empty()) {
    // Rows that read the same sample (guidance) add their gradients into it.
    const int64_t S = d_xt.shape[0];
    check_shape(d_xt.shape, Shape{S, P, F}, "CPHOI d_xt");
    View<T> d_tok_pred = scratch.alloc<T>({R * P, d});
    View<T> d_rows = scratch.alloc<T>({R * P, F});
    for (int64_t r = 0; r < R; ++r)
      copy_rows(d_tok_pred.data + r * P * d, d_out.data + (r * fr + C) * d, P * d);
    linear_backward<T>(d_rows, nullptr, d_tok_pred, CView<T>(), w_.pose_embedding);
    std::fill(d_xt.begin(), d_xt.end(), T(0));
    for (int64_t r = 0; r < R; ++r) {
      const int64_t s = mem.rows.source[r];
      HOI_CHECK(s < S, "CPHOI backward: memory row of sample ", s, " but d_xt has ", S, " samples");
      add_into(d_xt.data + s * P * F, d_rows.data + r * P * F, P * F);
    }
  }
  if (param_grads) {
    linear_backward<T>(View<T>{}, &g->pose_embedding, d_out, tape.x_in, w_.pose_embedding);
    add_row_vector_backward<T>(g->time_type, d_time_tok);
    timestep_embedder_backward<T>(g->embed_timestep, d_time_tok, w_.embed_timestep, tape.time, scratch);
  }
}

template <class T>
void Cphoi<T>::backward_condition(const CphoiMemory<T>& mem, Arena& scratch) const {
  HOI_CHECK(g_ && mem.recorded, "CPHOI backward_condition: needs a gradient store and a recorded memory");
  const int64_t R = mem.rows.size(), len = mem.len, d = cfg_.latent_dim, n = cfg_.n_points;
  const int64_t B = mem.tfm_features.shape[0], L = mem.text.len, dt = cfg_.text_feature_dim();
  const int64_t pn_dim = cfg_.pointnet.out_dim, feat_dim = mem.point_features.cols();
  const CphoiW<T>& g = *g_;
  ArenaScope scope(scratch);

  View<T> d_tokens = scratch.zeros<T>({R * len, d});
  for (size_t l = 0; l < w_.layers.size(); ++l)
    project_kv_backward<T>(d_tokens, &g.layers[l].multihead_attn, mem.d_kv[l],
                           mem.tokens.reshape({R * len, d}), w_.layers[l].multihead_attn,
                           /*accumulate_dm=*/true);

  // Gather the token gradients per condition sample.
  View<T> d_tfm = scratch.zeros<T>({B, d});
  View<T> d_pts = scratch.zeros<T>({B * n, d});
  View<T> d_txt = scratch.zeros<T>({std::max<int64_t>(B * L, 1), d});
  View<T> d_null = scratch.zeros<T>({1, d});  // summed over the text tokens of text-zeroed rows
  for (int64_t r = 0; r < R; ++r) {
    const int64_t s = mem.rows.source[r];
    const T* row = d_tokens.data + r * len * d;
    add_into(d_tfm.data + s * d, row, d);
    add_into(d_pts.data + s * n * d, row + d, n * d);
    for (int64_t j = 0; j < L; ++j)
      add_into(mem.rows.text_null[r] ? d_null.data : d_txt.data + (s * L + j) * d, row + (1 + n + j) * d, d);
  }
  add_row_vector_backward<T>(g.init_tfm_type, d_tfm);
  linear_backward<T>(View<T>{}, &g.init_tfm, d_tfm, mem.tfm_features, w_.init_tfm);

  add_row_vector_backward<T>(g.points_type, d_pts);
  View<T> d_feat = scratch.alloc<T>({B * n, feat_dim});
  linear_backward<T>(d_feat, &g.embed_obj, d_pts, mem.point_features, w_.embed_obj);
  View<T> d_pn = scratch.alloc<T>({B, n, pn_dim});
  for (int64_t i = 0; i < B * n; ++i) copy_rows(d_pn.data + i * pn_dim, d_feat.data + i * feat_dim, pn_dim);
  pointnet_backward<T>(View<T>{}, &g.object_encoder, d_pn, *mem.graph, w_.object_encoder, cfg_.pointnet,
                       *mem.pointnet_tape, scratch);

  add_row_vector_backward<T>(g.text_type, d_null);
  add_into(g.embed_text.bias.data, d_null.data, d);
  if (L > 0) {
    add_row_vector_backward<T>(g.text_type, d_txt.row_block(0, B * L));
    View<T> d_text_feat = scratch.alloc<T>({B, L, dt});
    linear_backward<T>(d_text_feat.reshape({B * L, dt}), &g.embed_text, d_txt.row_block(0, B * L),
                       mem.text.tokens.reshape({B * L, dt}), w_.embed_text);
    if (text_ && mem.text.recording) text_->backward(d_text_feat, mem.text, scratch);
  }
}

template struct CphoiW<float>;
template struct CphoiW<double>;
template CphoiW<float> bind_cphoi<float>(const Binder<float>&, const CphoiConfig&);
template CphoiW<double> bind_cphoi<double>(const Binder<double>&, const CphoiConfig&);
template class Cphoi<float>;
template class Cphoi<double>;

}  // namespace hoidini::nn
