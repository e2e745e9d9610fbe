// `hoidini eval`: the paper's Table 1 on held-out sequences (docs/eval.md). For every sequence of
// the datasets' split (the first --sequences, round-robin over objects; those of the library's
// held-out objects also get a table of their own) and every seed, a generation request starts from
// the sequence's own first frames in its own scene, with the data's object position at the last
// output frame as the requested goal (location only), and each mode runs through the generator; the
// metrics of every output (mean ± std over sequences and seeds) sit next to the data's own over the
// same frames, with the quality checks (the prompt's action and hand from the dataset's labels)
// and the diversity across seeds.
#include <omp.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include "args.h"
#include "commands.h"
#include "data/synth_labels.h"
#include "eval/diversity.h"
#include "data_paths.h"
#include "dataset_objects.h"
#include "eval_table.h"
#include "generator.h"
#include "hash.h"
#include "nn/atomic_file.h"
#include "nn/check.h"
#include "progress_bar.h"
#include "prompt_eval.h"
#include "request_flags.h"

namespace hoidini::cli {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;
constexpr int64_t J = body::kJoints, A = body::kAnchors;

struct EvalFlags {
  std::string data, out, split = "test", prompts, subset;
  int threads = 0;
  int64_t limit = 16, seeds = 2, frames = 115;
  std::vector<std::string> modes;  // empty: all six
  api::DnoRequest dno;
  api::DataOverrides paths;
};

Args eval_args(EvalFlags& f) {
  Args a("usage: hoidini eval --data DIR[,DIR...] --out DIR [options]\n"
         "       hoidini eval --prompts FILE [--subset NAME] --out DIR [options]");
  a.option("--data", f.data, "DIR[,DIR...]",
           "datasets (hoidini synthesize); their held-out sequences are the jobs, and\nthose of the library's "
           "held-out objects also get a table of their own")
      .option("--out", f.out, "DIR", "gets eval.json (every output's metrics) and eval.md (the table)")
      .option("--split", f.split, "NAME", "test (default) or val")
      .option("--sequences", f.limit, "N", "at most N sequences, round-robin over objects (default 16)")
      .option("--seeds", f.seeds, "K", "samples per sequence, seeds 0..K-1 (default 2; diversity needs 2)")
      .option("--frames", f.frames, "N", "output frames, the 15-frame start included (default 115)")
      .option("--modes", f.modes, "M1,M2,...", "the modes (default all six: docs/dno.md)")
      .option("--prompts", f.prompts, "FILE",
              "instead of datasets, a prompt set (tests/data/prompt_set.json): each prompt\nin the canonical "
              "scene with its labels; a rerun resumes (docs/eval.md)")
      .option("--subset", f.subset, "NAME", "the prompt set's subset (smoke, ab16, full24), or prompt ids ID1,ID2,...\n(default all)")
      .option("--threads", f.threads, "N", "each job's OpenMP threads (default: every core)");
  add_dno_options(a, f.dno);
  a.option("--model", f.paths.model, "PATH", "model file (default $HOIDINI_MODEL, else the data folder's)")
      .option("--data-dir", f.paths.data_dir, "DIR", "the data folder (default $HOIDINI_DATA_DIR, else the install's)");
  return a;
}

// A sequence to evaluate: its dataset and entry, and whether its object is held out of training.
struct Pick {
  const data::Dataset* dataset = nullptr;
  data::DatasetEntry entry;
  bool held_out = false;
};

// Up to `limit` entries of a split, taken round-robin over their objects (so every object counts).
std::vector<Pick> pick(const std::vector<Pick>& entries, int64_t limit) {
  std::map<std::string, std::vector<Pick>> by_object;
  for (const Pick& e : entries) by_object[e.entry.object].push_back(e);
  std::vector<Pick> out;
  for (size_t i = 0; static_cast<int64_t>(out.size()) < limit; ++i) {
    bool any = false;
    for (auto& [name, list] : by_object)
      if (i < list.size() && static_cast<int64_t>(out.size()) < limit) out.push_back(list[i]), any = true;
    if (!any) break;
  }
  return out;
}

// The modes asked for, checked (UsageError).
std::vector<dno::Mode> eval_modes(const std::vector<std::string>& names) {
  std::vector<dno::Mode> modes;
  if (names.empty()) modes.assign(dno::kModes.begin(), dno::kModes.end());
  for (const std::string& name : names) {
    const std::optional<dno::Mode> m = dno::find_mode(name);
    if (!m) throw UsageError("--modes " + api::mode_choice(name));
    if (std::find(modes.begin(), modes.end(), *m) != modes.end())
      throw UsageError("--modes: '" + name + "' is listed twice");
    modes.push_back(*m);
  }
  return modes;
}

// The sequences of the datasets' split, the held-out objects marked. Throws Error.
std::vector<Pick> eval_sequences(const std::vector<data::Dataset>& datasets, const api::ObjectLibrary& objects,
                                 const EvalFlags& f) {
  std::vector<Pick> all;
  for (const data::Dataset& d : datasets)
    for (const data::DatasetEntry& e : d.split(f.split)) {
      const api::LibraryObject* o = objects.find(e.object);
      all.push_back({&d, e, o && o->held_out});
    }
  std::vector<Pick> picked = pick(all, f.limit);
  HOI_CHECK(!picked.empty(), f.data, ": no sequence in split '", f.split, "'");
  return picked;
}

// A dataset entry's labels for the prompt checks: its action and hand (the end is the action's own).
eval::PromptLabels entry_labels(const data::DatasetEntry& e) {
  eval::PromptLabels l;
  if (const std::optional<eval::StepKind> s = eval::find_step(e.action)) l.steps.push_back({*s});
  l.hand = eval::find_hand(e.hand).value_or(eval::HandLabel::Either);
  return l;
}

// One sequence's job for a seed and mode.
api::GenerationRequest sequence_request(const data::DatasetEntry& e, const std::shared_ptr<const data::Sequence>& seq,
                                        const api::ObjectRequest& object, const EvalFlags& f, uint64_t seed,
                                        dno::Mode mode) {
  api::GenerationRequest r;
  r.prompt = seq->prompt;
  r.labels = entry_labels(e);
  r.object = object;
  r.start.sequence = seq;
  r.frames = std::min(f.frames, seq->frames());
  // The data's object position at the last output frame, location only (CHOIS's end-position
  // condition; the error is measured on the position): with the rotation as well, its geodesic
  // angle in radians outweighed the squared translation in metres (docs/results.md).
  api::GoalRequest goal;
  goal.frame = r.frames - 1;
  std::copy_n(seq->object_trans.begin() + goal.frame * 3, 3, goal.translation.begin());
  r.goals = {goal};
  r.seed = seed;
  r.mode = mode;
  r.dno = f.dno;
  return r;
}

// Frames [0, F) of a sequence.
data::Sequence cut(const data::Sequence& s, int64_t F) {
  data::Sequence c = s;
  c.pose.resize(F * J * 3);
  c.trans.resize(F * 3);
  c.joints.resize(F * J * 3);
  c.object_rot.resize(F * 9);
  c.object_trans.resize(F * 3);
  c.contacts.resize(F * A);
  c.local_points.resize(F * A * 3);
  return c;
}

// What the run gathers: the table's rows over every sequence ([0]) and over those of held-out
// objects ([1]), and eval.json's per-sequence records.
struct EvalRun {
  std::array<EvalRow, 2> data;
  std::array<std::vector<EvalRow>, 2> rows;
  int64_t held_out = 0;
  json sequences = json::array();
};

// Runs every mode and seed of one sequence into the run's rows.
void eval_sequence(const Pick& p, const api::Generator& gen, const EvalFlags& f, const std::vector<dno::Mode>& modes,
                   EvalRun& run, const std::function<void(const std::string&)>& done) {
  const data::DatasetEntry& e = p.entry;
  const auto seq = std::make_shared<const data::Sequence>(p.dataset->load(e));
  const int groups = p.held_out ? 2 : 1;  // the rows a result goes into
  run.held_out += p.held_out;
  const int64_t F = std::min(f.frames, seq->frames()), C = gen.model().config().context_len;
  const api::ObjectRequest object = dataset_object(gen.objects(), p.dataset->dir(), seq->object);
  const geometry::Mesh& mesh = object.mesh ? object.mesh->loaded.mesh : gen.objects().mesh(object.library);
  const data::Sequence window = cut(*seq, F);
  const eval::PromptLabels labels = entry_labels(e);
  const eval::SampleEvaluation de =
      data::evaluate_sequence(gen.body(), geometry::Scene(mesh), window, &labels, gen.classifier());
  const json data_metrics = api::evaluation_json(de);
  for (int g = 0; g < groups; ++g) run.data[g].add(data_metrics, e.action);
  json seq_json = {{"id", e.id},         {"data_dir", p.dataset->dir()},     {"prompt", e.prompt},
                   {"object", e.object}, {"held_out", p.held_out},           {"frames", F},
                   {"data", data_metrics}, {"outputs", json::array()}};
  std::vector<std::vector<api::Animation>> per_mode(modes.size());
  for (int64_t seed = 0; seed < f.seeds; ++seed)
    for (size_t m = 0; m < modes.size(); ++m) {
      api::GenerationResult r =
          gen.run(sequence_request(e, seq, object, f, static_cast<uint64_t>(seed), modes[m]));
      api::SampleOutput& o = r.outputs.front();
      for (int g = 0; g < groups; ++g) run.rows[g][m].add(o.json["metrics"], e.action);
      seq_json["outputs"].push_back({{"mode", dno::mode_name(modes[m])}, {"seed", seed}, {"metrics", o.json["metrics"]}});
      per_mode[m].push_back(std::move(o.animation));
      done(e.id + " seed " + std::to_string(seed) + " " + dno::mode_name(modes[m]));
    }
  for (size_t m = 0; m < modes.size(); ++m) {
    double sum = 0;
    int64_t pairs = 0;
    for (size_t a = 0; a < per_mode[m].size(); ++a)
      for (size_t b = a + 1; b < per_mode[m].size(); ++b, ++pairs)
        sum += eval::motion_distance(per_mode[m][a].joint_positions.data(), per_mode[m][b].joint_positions.data(), F, C);
    if (pairs)
      for (int g = 0; g < groups; ++g) run.rows[g][m].diversity.push_back(sum / double(pairs));
  }
  run.sequences.push_back(seq_json);
}

// eval.json and eval.md into the folder; returns the table printed.
std::string write_eval(const EvalRun& run, const EvalFlags& f, const std::vector<dno::Mode>& modes,
                       const std::vector<Pick>& picks, const api::Generator& gen) {
  std::vector<std::string> names = {"data"}, mode_names;
  for (dno::Mode m : modes) mode_names.push_back(dno::mode_name(m));
  names.insert(names.end(), mode_names.begin(), mode_names.end());
  const eval::RealEmbeddings* real = gen.classifier() ? &gen.classifier()->real() : nullptr;
  const json summary = eval_summary(run.data[0], mode_names, run.rows[0], real);
  std::string table = eval_table(summary, names);
  json held_out = nullptr;
  if (run.held_out > 0) {
    held_out = eval_summary(run.data[1], mode_names, run.rows[1], real);
    table += "\nHeld-out objects (" + std::to_string(run.held_out) + " of " + std::to_string(picks.size()) +
             " sequences):\n\n" + eval_table(held_out, names);
  }
  const json record = {{"command", "eval"},
                       {"version", HOIDINI_VERSION},
                       {"model",
                        {{"file", fs::path(gen.model().path).filename().string()},
                         {"fnv1a64", api::hex64(gen.model().fnv1a64)}}},
                       {"data", f.data},
                       {"split", f.split},
                       {"sequences", picks.size()},
                       {"seeds", f.seeds},
                       {"frames", f.frames},
                       {"modes", mode_names},
                       {"threads", omp_get_max_threads()},
                       {"dno", f.dno.to_json()},
                       {"summary", summary},
                       {"held_out_sequences", run.held_out},
                       {"summary_held_out", held_out},
                       {"per_sequence", run.sequences}};
  fs::create_directories(f.out);
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"eval.json", record.dump(2) + "\n"},
                                   std::pair<std::string, std::string>{"eval.md", table}})
    nn::write_file_atomically((fs::path(f.out) / name).string(), [&](std::ostream& o) { o << text; });
  return table;
}

// Every job's request checked before the first runs: a bad option fails in seconds, not hours.
void check_requests(const std::vector<Pick>& picks, const api::Generator& gen, const EvalFlags& f,
                    const std::vector<dno::Mode>& modes) {
  const int64_t C = gen.model().config().context_len;
  for (const Pick& p : picks) {
    HOI_CHECK(p.entry.frames > C, p.dataset->dir(), ": sequence ", p.entry.id, " has ", p.entry.frames,
              " frames, fewer than the ", C + 1, " a job needs");
    const auto seq = std::make_shared<const data::Sequence>(p.dataset->load(p.entry));
    const api::ObjectRequest object = dataset_object(gen.objects(), p.dataset->dir(), seq->object);
    for (dno::Mode m : modes) {
      const std::vector<api::FieldViolation> v = gen.check(sequence_request(p.entry, seq, object, f, 0, m));
      if (!v.empty()) throw api::JobError(v);
    }
  }
}

int run_eval(const EvalFlags& f) {
  try {
    const std::vector<dno::Mode> modes = eval_modes(f.modes);
    if (!f.prompts.empty()) {
      const PromptEvalOptions o{f.prompts, f.subset, f.out,     f.seeds, modes,
                                f.dno,     f.threads, api::resolve_data_paths(f.paths)};
      std::printf("%s", run_prompt_eval(o).c_str());
      return 0;
    }
    HOI_CHECK(!fs::exists(f.out) || fs::is_directory(f.out), f.out, ": exists and is not a directory");
    std::vector<data::Dataset> datasets;
    for (size_t a = 0; a <= f.data.size();) {
      const size_t b = std::min(f.data.find(',', a), f.data.size());
      if (b == a) throw UsageError("--data: an empty directory name in '" + f.data + "'");
      datasets.push_back(data::Dataset::open(f.data.substr(a, b - a)));
      a = b + 1;
    }
    const std::unique_ptr<api::Generator> gen = api::Generator::load(api::resolve_data_paths(f.paths));
    const std::vector<Pick> picks = eval_sequences(datasets, gen->objects(), f);
    check_requests(picks, *gen, f, modes);
    EvalRun run;
    for (auto& r : run.rows) r.resize(modes.size());
    if (gen->classifier()) {  // whose readings the realism figures count
      for (EvalRow& d : run.data) d.classifier = gen->classifier()->id();
      for (auto& rows : run.rows)
        for (EvalRow& r : rows) r.classifier = gen->classifier()->id();
    }
    const int64_t total = static_cast<int64_t>(picks.size()) * f.seeds * static_cast<int64_t>(modes.size());
    ProgressBar bar("eval", total, "output");
    int64_t done = 0;
    const auto start = std::chrono::steady_clock::now();
    const auto progress = [&](const std::string& note) {
      ++done;
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      bar.update(done, s / double(done), note);
    };
    for (const Pick& p : picks) eval_sequence(p, *gen, f, modes, run, progress);
    bar.finish();
    std::printf("%s", write_eval(run, f, modes, picks, *gen).c_str());
    return 0;
  } catch (const UsageError& e) {
    return failure("eval", e.what(), 2);
  } catch (const api::JobError& e) {
    return failure("eval", e.kind() == api::ErrorKind::InvalidArgument ? flag_messages(e.violations(), {}) : e.what(), 1);
  } catch (const std::exception& e) {
    return failure("eval", e.what(), 1);
  }
}

}  // namespace

int eval_command(const Words& words) {
  EvalFlags f;
  Args args = eval_args(f);
  const auto check = [&] {
    if (f.data.empty() == f.prompts.empty() || f.out.empty())
      throw UsageError("--data DIR or --prompts FILE (one of them) and --out DIR are required");
    if (!f.subset.empty() && f.prompts.empty()) throw UsageError("--subset goes with --prompts");
    if (f.threads < 0 || f.threads > 256) throw UsageError("--threads must be in [0, 256], got " + std::to_string(f.threads));
    if (f.frames < 1 || f.frames > 4000) throw UsageError("--frames must be in [1, 4000], got " + std::to_string(f.frames));
    if (f.limit < 1 || f.limit > 10000) throw UsageError("--sequences must be in [1, 10000], got " + std::to_string(f.limit));
    if (f.seeds < 1 || f.seeds > 16) throw UsageError("--seeds must be in [1, 16], got " + std::to_string(f.seeds));
  };
  if (const std::optional<int> code = parse_command(args, words, "eval", check)) return *code;
  return run_eval(f);
}

}  // namespace hoidini::cli
