#include "generator.h"

#include <omp.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "body/builtin_body.h"
#include "diffusion/sampler.h"
#include "geometry/scene.h"
#include "hash.h"
#include "job.h"
#include "job_export.h"

namespace hoidini::api {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The job's OpenMP threads on the calling thread for the scope of the job.
class ThreadScope {
 public:
  explicit ThreadScope(int threads) : saved_(omp_get_max_threads()) { omp_set_num_threads(threads); }
  ~ThreadScope() { omp_set_num_threads(saved_); }
  ThreadScope(const ThreadScope&) = delete;
  ThreadScope& operator=(const ThreadScope&) = delete;

 private:
  int saved_;
};

// The pipeline's hooks: cancellation, and progress in the job's terms: its steps and work so far
// (`count`, which the hooks update) of its steps and work in all (`size`).
struct JobCount {
  int64_t steps = 0;
  double work = 0;
};
dno::PipelineHooks pipeline_hooks(const JobHooks& hooks, JobCount size, JobCount& count) {
  dno::PipelineHooks h;
  if (hooks.cancel) h.cancelled = [token = hooks.cancel] { return token->cancelled(); };
  if (hooks.progress)
    h.progress = [&hooks, size, &count](const dno::PipelineProgress& p) {
      ++count.steps, count.work += dno::step_cost(p.phase);
      hooks.progress({p.phase, p.segment, p.segments, p.step, p.steps, count.steps, size.steps,
                      std::min(count.work, size.work), size.work, p.lr, p.loss, p.terms});
    };
  return h;
}

// Runs a prepared job and exports its outputs.
GenerationResult run_job(const GenerationRequest& req, const PreparedJob& job, const GenerationModel& model,
                         const eval::ActionClassifier* classifier, const body::BodyModel& body,
                         const JobHooks& hooks, Clock::time_point t_start) {
  const nn::CphoiConfig& cfg = model.config();
  const int64_t C = cfg.context_len, K = req.samples, D = repr::kFeatureDim, T = cfg.diffusion_steps;
  const double t_prepare = seconds_since(t_start);

  const Clock::time_point t_cond = Clock::now();
  JobCondition condition(model, job.prompt.text, *job.mesh, K, job.seed, req.guidance);
  const double t_condition = seconds_since(t_cond);

  const Clock::time_point t_samp = Clock::now();
  const diffusion::Schedule schedule = diffusion::Schedule::cosine(T);
  const dno::LossScene loss_scene(body, *job.mesh, job.scene.table, loss_points_seed(job.seed));
  JobCount count;
  const dno::PipelineHooks ph = pipeline_hooks(
      hooks,
      {dno::pipeline_steps(job.options, job.segments, T), dno::pipeline_work(job.options, job.segments, T)},
      count);
  dno::PipelineResult out;
  try {
    out = dno::run_pipeline(condition.segment_model(), schedule, model.normalizer, loss_scene,
                            nn::CView<float>(job.prefix.data(), {K, C, D}),
                            nn::CView<float>(job.decode_tfm.data(), {K, 4, 4}), req.frames, job.seed, job.goals,
                            job.options, ph);
  } catch (const diffusion::Cancelled&) {
    throw JobError(ErrorKind::Cancelled, "generation cancelled");
  }
  const double t_sampling = seconds_since(t_samp);

  const Clock::time_point t_exp = Clock::now();
  GenerationResult result;
  result.provenance = job_provenance(req, job, model);
  result.warnings = job.warnings;
  const geometry::Scene object_scene(*job.mesh);
  const MetricScene metric_scene{&body, &object_scene, &loss_scene, &model.normalizer, classifier};
  const ExportContext ctx{&model,       &body,
                          &job,         &metric_scene,
                          &out.goals,   !job.goals.empty(),
                          req.labels ? &*req.labels : nullptr, &out.noise_seeds,
                          &out.candidates_tried,  &result.provenance};
  const dno::ContactPlan* plan = out.plan ? &*out.plan : nullptr;
  for (int64_t k = 0; k < K; ++k) {
    const std::string name = "sample_" + std::to_string(k);
    result.outputs.push_back(export_output(ctx, out.final, k, name, plan));
    if (req.keep_phases && req.mode != dno::Mode::InferenceOnly) {
      result.outputs.push_back(export_output(ctx, out.phase0, k, name + "_phase0", nullptr));
      if (out.phase1) result.outputs.push_back(export_output(ctx, *out.phase1, k, name + "_phase1", nullptr));
    }
  }
  result.log = std::move(out.log);
  json phases = json::object();
  for (const auto& [phase, sec] : out.seconds) phases[phase + "_s"] = sec;
  result.timings = {{"prepare_s", t_prepare}, {"condition_s", t_condition},     {"sampling_s", t_sampling},
                    {"phases", phases},       {"export_s", seconds_since(t_exp)}, {"total_s", seconds_since(t_start)}};
  return result;
}

}  // namespace

Generator::Generator(std::unique_ptr<const GenerationModel> model, body::BodyModel body,
                     ObjectLibrary objects, RequestLimits limits,
                     std::unique_ptr<const eval::ActionClassifier> classifier)
    : model_(std::move(model)),
      body_(std::move(body)),
      objects_(std::move(objects)),
      limits_(limits),
      classifier_(std::move(classifier)) {}

std::unique_ptr<Generator> Generator::load(const DataPaths& paths, RequestLimits limits) {
  std::unique_ptr<eval::ActionClassifier> classifier;
  if (std::filesystem::exists(paths.classifier)) {
    classifier = std::make_unique<eval::ActionClassifier>(eval::ActionClassifier::load(paths.classifier));
    classifier->set_id(hex64(fnv1a64_file(paths.classifier)));
  } else {
    HOI_CHECK(!paths.classifier_named, paths.classifier,
              ": no such action classifier file ($HOIDINI_CLASSIFIER)");
  }
  return std::make_unique<Generator>(load_generation_model(paths.model), body::load_builtin_body(paths.body),
                                     ObjectLibrary::open(paths.objects), limits, std::move(classifier));
}

GenerationResult Generator::run(const GenerationRequest& request, const JobHooks& hooks) const {
  const Clock::time_point t_start = Clock::now();
  try {
    // The whole job (its start state included) on the request's threads; a count out of range is
    // refused by prepare_job.
    const bool own = request.threads > 0 && request.threads <= limits_.max_threads;
    const ThreadScope threads(own ? request.threads : omp_get_max_threads());
    const PreparedJob job = prepare_job(request, *model_, body_, objects_, limits_);
    if (hooks.warning)
      for (const std::string& w : job.warnings) hooks.warning(w);
    return run_job(request, job, *model_, classifier_.get(), body_, hooks, t_start);
  } catch (const JobError&) {
    throw;
  } catch (const std::exception& e) {
    throw JobError(ErrorKind::Internal, e.what());
  }
}

std::vector<FieldViolation> Generator::check(const GenerationRequest& request) const {
  try {
    prepare_job(request, *model_, body_, objects_, limits_);
    return {};
  } catch (const JobError& e) {
    if (e.kind() == ErrorKind::InvalidArgument) return e.violations();
    throw;
  } catch (const std::exception& e) {
    throw JobError(ErrorKind::Internal, e.what());
  }
}

std::string losses_csv(const std::vector<dno::PipelineProgress>& log) {
  std::string csv = "phase,segment,step,sample,lr,loss";
  for (int t = 0; t < dno::kTerms; ++t) csv += std::string(",") + dno::term_name(t);
  csv += ",diff,decorrelation\n";
  char buf[64];
  const auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, ",%.9g", v);
    csv += buf;
  };
  for (const dno::PipelineProgress& p : log)
    for (size_t b = 0; b < p.loss.size(); ++b) {
      csv += std::string(dno::phase_name(p.phase)) + "," + std::to_string(p.segment) + "," + std::to_string(p.step) +
             "," + std::to_string(b);
      num(p.lr);
      num(p.loss[b]);
      for (int t = 0; t < dno::kTerms; ++t) num(p.terms[b * dno::kTerms + t]);
      num(p.diff.empty() ? 0.0 : p.diff[b]);
      num(p.decorrelation.empty() ? 0.0 : p.decorrelation[b]);
      csv += "\n";
    }
  return csv;
}

}  // namespace hoidini::api
