#include "prompt_eval.h"

#include <omp.h>

#include <filesystem>
#include <fstream>

#include "eval_table.h"
#include "generator.h"
#include "nn/atomic_file.h"
#include "nn/check.h"
#include "progress_bar.h"
#include "prompt_set.h"

namespace hoidini::cli {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct Job {
  const PromptCase* prompt = nullptr;
  dno::Mode mode = dno::Mode::Hoidini;
  uint64_t seed = 0;
  std::string file;  // DIR/jobs/<id>__<mode>__s<seed>__t<threads>.json
};

api::GenerationRequest job_request(const Job& j, const PromptEvalOptions& o) {
  api::GenerationRequest r;
  r.prompt = j.prompt->prompt;
  r.object.library = j.prompt->object;
  r.frames = j.prompt->frames;
  r.seed = j.seed;
  r.mode = j.mode;
  r.dno = o.dno;
  r.threads = o.threads;
  r.labels = j.prompt->labels;
  return r;
}

// The selection's jobs in order, with the file each one's result goes to.
std::vector<Job> plan(const std::vector<PromptCase>& cases, const PromptEvalOptions& o, int threads) {
  std::vector<Job> jobs;
  for (const PromptCase& c : cases)
    for (uint64_t s = 0; s < uint64_t(o.seeds); ++s)
      for (dno::Mode m : o.modes)
        jobs.push_back({&c, m, s,
                        (fs::path(o.out) / "jobs" /
                         (c.id + "__" + dno::mode_name(m) + "__s" + std::to_string(s) + "__t" + std::to_string(threads) +
                          ".json"))
                            .string()});
  return jobs;
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

// The tables over the saved jobs: per mode the metrics and shares (with the realism figures against
// the classifier's held-out real sequences when the jobs were read by it); per mode and action the share of
// adherent jobs and of jobs the classifier recognised as the prompt's action (its id's first part).
std::string tables(const std::vector<Job>& jobs, const PromptEvalOptions& o,
                   const eval::ActionClassifier* classifier, json& summary) {
  const eval::RealEmbeddings* real = classifier ? &classifier->real() : nullptr;
  std::vector<std::string> modes, actions;
  for (dno::Mode m : o.modes) modes.push_back(dno::mode_name(m));
  std::map<std::string, EvalRow> rows;
  if (classifier)
    for (const std::string& m : modes) rows[m].classifier = classifier->id();
  std::map<std::string, std::map<std::string, std::array<int64_t, 2>>> by_action;  // mode -> action -> {ok, n}
  for (const Job& j : jobs) {
    const json r = read_json(j.file);
    const std::string mode = dno::mode_name(j.mode);
    rows[mode].add(r["metrics"], j.prompt->action);
    std::array<int64_t, 2>& n = by_action[mode][j.prompt->action];
    n[0] += r["metrics"]["prompt_checks"]["passed"].get<bool>(), ++n[1];
    if (std::find(actions.begin(), actions.end(), j.prompt->action) == actions.end()) actions.push_back(j.prompt->action);
  }
  summary = json::object();
  for (const std::string& m : modes) summary[m] = row_json(rows[m], real);
  if (real && real->stats.count > 0) summary["real_held_out"] = real_json(*real);
  std::string t = eval_table(summary, modes);
  // (Appended piece by piece: GCC 12 warns falsely on chains of string + in this function.)
  t += "\nAdherent jobs by action (every prompt check passes; \"recognised\": the classifier read the action "
       "asked):\n\n| |";
  for (const std::string& a : actions) t.append(" ").append(a).append(" |");
  t += "\n|---|";
  for (size_t i = 0; i < actions.size(); ++i) t += "---|";
  t += "\n";
  for (const std::string& m : modes) {
    t.append("| ").append(m).append(" |");
    json per = json::object();
    for (const std::string& a : actions) {
      const std::array<int64_t, 2> n = by_action[m][a];
      per[a] = {{"ok", n[0]}, {"n", n[1]}};
      t.append(" ").append(fraction(per[a])).append(" |");
    }
    summary[m]["adherent_by_action"] = per;
    t += "\n";
    if (!summary[m].contains("realism")) continue;
    t.append("| ").append(m).append(" recognised |");
    for (const std::string& a : actions) {
      const json& by = summary[m]["realism"]["by_action"];
      t.append(" ").append(by.contains(a) ? fraction(by[a]) : "–").append(" |");
    }
    t += "\n";
  }
  return t;
}

}  // namespace

std::string run_prompt_eval(const PromptEvalOptions& o) {
  const PromptSet set = read_prompt_set(o.prompts);
  const std::vector<PromptCase> cases = set.select(o.subset);
  HOI_CHECK(!cases.empty(), o.prompts, ": no prompt selected");
  const std::unique_ptr<api::Generator> gen = api::Generator::load(o.paths);
  const int threads = o.threads > 0 ? o.threads : omp_get_max_threads();
  const std::vector<Job> jobs = plan(cases, o, threads);
  for (const Job& j : jobs) {  // every job checked before the first runs
    const std::vector<api::FieldViolation> v = gen->check(job_request(j, o));
    if (!v.empty()) throw api::JobError(v);
  }
  fs::create_directories(fs::path(o.out) / "jobs");
  std::vector<const Job*> todo;
  for (const Job& j : jobs)
    if (!fs::exists(j.file)) todo.push_back(&j);
  if (todo.size() < jobs.size())
    std::fprintf(stderr, "eval: %zu of %zu jobs already done in %s\n", jobs.size() - todo.size(), jobs.size(),
                 o.out.c_str());
  ProgressBar bar("eval", int64_t(todo.size()), "job");
  const auto start = std::chrono::steady_clock::now();
  for (size_t i = 0; i < todo.size(); ++i) {
    const Job& j = *todo[i];
    const api::GenerationResult r = gen->run(job_request(j, o));
    const json record = {{"id", j.prompt->id},           {"prompt", j.prompt->prompt},    {"object", j.prompt->object},
                         {"mode", dno::mode_name(j.mode)}, {"seed", j.seed},              {"threads", threads},
                         {"frames", j.prompt->frames},    {"metrics", r.outputs[0].json["metrics"]},
                         {"noise", r.outputs[0].json["provenance"]["noise"]},
                         {"prompt_reading", r.provenance["prompt_reading"]}, {"timings", r.timings}};
    nn::write_file_atomically(j.file, [&](std::ostream& out) { out << record.dump(1) << "\n"; });
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    bar.update(int64_t(i) + 1, s / double(i + 1), j.prompt->id);
  }
  bar.finish();
  json summary;
  const std::string table = tables(jobs, o, gen->classifier(), summary);
  const json record = {{"version", HOIDINI_VERSION}, {"prompts", o.prompts}, {"subset", o.subset.empty() ? "all" : o.subset},
                       {"jobs", jobs.size()},        {"seeds", o.seeds},     {"threads", threads},
                       {"dno", o.dno.to_json()},     {"summary", summary}};
  nn::write_file_atomically((fs::path(o.out) / "prompts.json").string(), [&](std::ostream& out) { out << record.dump(2) << "\n"; });
  nn::write_file_atomically((fs::path(o.out) / "prompts.md").string(), [&](std::ostream& out) { out << table; });
  return table;
}

}  // namespace hoidini::cli
