// result-panel.js: the facts of one sample of a finished job, as text under the viewer: how the
// prompt was read, the quality metrics (docs/animation-json.md `metrics`), the plausibility checks
// and any prompt checks, and the warnings of the job and of the sample. Values are shown as the
// server gives them; keys keep their unit suffixes (`penetration_mm`).
import { el } from './dom.js';
import { formatNumber } from './format.js';

const CHECK_GROUPS = ['plausibility', 'prompt_checks'];

/** Fills `container` for `sample` (an entry of job.result.samples) and its animation JSON. */
export function renderResult(container, job, sample, animation) {
  const { metrics } = sample;
  const scalars = Object.entries(metrics).filter(
    ([key, value]) => !CHECK_GROUPS.includes(key) && !isObject(value),
  );
  container.replaceChildren(
    promptReading(job.result.promptReading),
    section('Metrics', definitionList(scalars)),
    ...CHECK_GROUPS.filter((key) => isObject(metrics[key])).map((key) => checks(key, metrics[key])),
    warnings([...job.result.warnings, ...(animation.provenance?.warnings ?? [])]),
  );
}

function promptReading(reading) {
  // What was not asked for (no end state, no move, no distance) is left out.
  const asked = (value) => value !== '' && value !== null && value !== false && !(Array.isArray(value) && !value.length);
  const understood = Object.entries(reading?.understood ?? {})
    .filter(([, value]) => asked(value))
    .map(([key, value]) => [key, Array.isArray(value) ? value.join(', ') : value]);
  const unknown = reading?.unknown?.length
    ? el('p', {}, `Not understood: ${reading.unknown.join(', ')}`)
    : null;
  return section('Prompt read as', definitionList(understood), unknown);
}

function checks(key, group) {
  const passed = group.passed;
  const verdict =
    passed === undefined
      ? null
      : el('p', { class: passed ? 'check-passed' : 'check-failed' }, passed ? 'passed' : 'failed');
  const entries = Object.entries(group).filter(([name]) => name !== 'passed');
  return section(
    key === 'plausibility' ? 'Plausibility checks' : 'Prompt checks',
    verdict,
    definitionList(entries),
  );
}

function warnings(list) {
  const unique = [...new Set(list.map((w) => (typeof w === 'string' ? w : JSON.stringify(w))))];
  const body = unique.length ? el('ul', {}, ...unique.map((w) => el('li', {}, w))) : el('p', {}, 'none');
  return section('Warnings', body);
}

function section(title, ...children) {
  return el('section', { class: 'result-section' }, el('h3', {}, title), ...children);
}

function definitionList(entries) {
  return el(
    'dl',
    {},
    ...entries.flatMap(([key, value]) => [el('dt', {}, key), el('dd', {}, display(value))]),
  );
}

function display(value) {
  if (typeof value === 'boolean') return value ? 'yes' : 'no';
  if (isObject(value) || Array.isArray(value)) return JSON.stringify(value);
  return formatNumber(value);
}

function isObject(value) {
  return value !== null && typeof value === 'object' && !Array.isArray(value);
}
