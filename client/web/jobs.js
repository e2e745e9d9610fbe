// jobs.js: the job list. Every job the user submitted here (its id kept in localStorage, so the list
// survives a reload) or opened by its permalink is a card: state, a progress bar with phase and
// ETA, the DNO loss plot, the job's error, Cancel and Delete, and the permalink `#jobs/<id>`. A job
// that is not done is followed through its event stream (from its first event, so that the plot is
// whole after a reload). onChange(id, job) is called on every change of a job, with null when the
// job was deleted; reportError(error) gets the errors that belong to no field.
import { el } from './dom.js';
import { describeError, formatNumber, formatSeconds } from './format.js';
import { drawLossPlot } from './loss-plot.js';
import { store } from './store.js';

const GONE_REASONS = new Set(['JOB_NOT_FOUND', 'JOB_EXPIRED']);

export class JobList {
  constructor(list, { client, onChange, reportError }) {
    this.list = list;
    this.client = client;
    this.onChange = onChange;
    this.reportError = reportError;
    this.entries = new Map(); // id -> {job, progress, losses, total, note, card, watch}
    this.selectedId = null;
  }

  /**
   * Loads the stored jobs not yet in the list, dropping those the server no longer has, and follows
   * again the unfinished ones whose stream failed (after a 401, say).
   */
  async restore() {
    for (const entry of this.entries.values()) if (!entry.job.done && !entry.watch) this.#watch(entry);
    const ids = store.jobIds().filter((id) => !this.entries.has(id));
    await Promise.all(ids.map((id) => this.open(id)));
  }

  /** Makes sure job `id` is in the list (fetching it); resolves with the Job, or null. */
  async open(id) {
    if (this.entries.has(id)) return this.entries.get(id).job;
    try {
      const job = await this.client.getJob(id);
      this.add(job);
      return job;
    } catch (error) {
      if (GONE_REASONS.has(error.reason)) store.removeJobId(id);
      else this.reportError(error);
      return null;
    }
  }

  /** Adds a job (just submitted, or fetched) to the list and the store, and follows it. */
  add(job) {
    if (this.entries.has(job.id)) return;
    store.addJobId(job.id);
    const entry = {
      job,
      progress: job.progress,
      losses: [],
      total: 0,
      note: '',
      card: jobCard(job),
      watch: null,
    };
    entry.card.cancel.addEventListener('click', () => this.#cancel(job.id));
    entry.card.remove.addEventListener('click', () => this.#delete(job.id));
    this.entries.set(job.id, entry);
    this.#insertCard(entry);
    this.#render(entry);
    if (!job.done) this.#watch(entry);
    this.onChange(job.id, job);
  }

  /** Highlights job `id`'s card (null: none). */
  select(id) {
    this.selectedId = id;
    for (const [jobId, entry] of this.entries) {
      entry.card.root.classList.toggle('selected', jobId === id);
      if (jobId === id) entry.card.link.setAttribute('aria-current', 'page');
      else entry.card.link.removeAttribute('aria-current');
    }
  }

  /** Newest first: before the first card of an older job. */
  #insertCard(entry) {
    const older = [...this.list.children].find(
      (card) => this.entries.get(card.dataset.jobId).job.createTime < entry.job.createTime,
    );
    this.list.insertBefore(entry.card.root, older ?? null);
    this.select(this.selectedId);
  }

  /** Follows the job's events from its first one that the server still has (the plot starts over). */
  #watch(entry) {
    entry.watch = new AbortController();
    entry.losses = [];
    const onEvent = (event) => this.#onEvent(entry, event);
    const onRetry = () => {
      entry.note = 'reconnecting…';
      this.#render(entry);
    };
    this.client
      .watchJob(entry.job.id, onEvent, { signal: entry.watch.signal, lastEventId: '0', onRetry })
      .catch((error) => {
        if (error.name === 'AbortError') return;
        entry.watch = null;
        entry.note = describeError(error);
        this.#render(entry);
        if (error.httpStatus === 401) this.reportError(error);
      });
  }

  #onEvent(entry, { event, data }) {
    entry.note = '';
    if (event === 'state' || event === 'completed') {
      this.#accept(entry, data);
    } else if (event === 'progress') {
      entry.progress = data;
      entry.total = data.total;
      if (data.loss !== null) entry.losses.push({ done: data.done, loss: data.loss, phase: data.phase });
    } else if (event === 'error') {
      entry.note = `${data.message}; reconnecting…`;
    }
    this.#render(entry);
  }

  /**
   * Takes a snapshot of the job unless it is older than the one shown: the answer to :cancel
   * (CANCELLING) may arrive after the stream's `completed` (CANCELLED), and a finished job never changes.
   */
  #accept(entry, job) {
    if (entry.job.done || job.updateTime < entry.job.updateTime) return;
    entry.job = job;
    entry.progress = job.progress ?? entry.progress;
    this.onChange(job.id, job);
  }

  async #cancel(id) {
    const entry = this.entries.get(id);
    try {
      this.#accept(entry, await this.client.cancelJob(id));
      this.#render(entry);
    } catch (error) {
      this.reportError(error);
    }
  }

  async #delete(id) {
    const entry = this.entries.get(id);
    try {
      await this.client.deleteJob(id);
    } catch (error) {
      if (!GONE_REASONS.has(error.reason)) {
        this.reportError(error);
        return;
      }
    }
    entry.watch?.abort();
    entry.card.root.remove();
    this.entries.delete(id);
    store.removeJobId(id);
    this.onChange(id, null);
  }

  #render(entry) {
    const { job, progress, card } = entry;
    card.root.dataset.state = job.state;
    card.state.textContent = job.state;
    card.progress.value = job.state === 'SUCCEEDED' ? 1 : (progress?.fraction ?? 0);
    card.progressText.textContent = [progressLine(job, progress), entry.note].filter(Boolean).join(' · ');
    card.error.textContent = job.error && job.state !== 'CANCELLED' ? job.error.message : '';
    card.cancel.disabled = job.done || job.state === 'CANCELLING';
    card.remove.disabled = !job.done;
    card.plot.hidden = entry.losses.length === 0;
    if (!card.plot.hidden) drawLossPlot(card.plot, entry.losses, entry.total);
  }
}

/** The card's elements; the job's fixed facts are filled in once. */
function jobCard(job) {
  const title = job.request.prompt;
  const link = el(
    'a',
    { href: `#jobs/${job.id}`, class: 'job-title', title: `Permalink of job ${job.id}` },
    title,
  );
  const state = el('span', { class: 'job-state', role: 'status' });
  const progress = el('progress', { max: 1, value: 0, 'aria-label': `Progress of "${title}"` });
  const progressText = el('p', { class: 'job-progress-text' });
  const plot = el('canvas', { class: 'loss-plot', role: 'img', 'aria-label': 'DNO loss', hidden: true });
  const error = el('p', { class: 'job-error' });
  const cancel = el('button', { type: 'button', 'aria-label': `Cancel "${title}"` }, 'Cancel');
  const remove = el('button', { type: 'button', 'aria-label': `Delete "${title}"` }, 'Delete');
  const root = el(
    'li',
    { class: 'job', 'data-job-id': job.id },
    el('div', { class: 'job-head' }, state, link),
    el('p', { class: 'job-meta' }, jobFacts(job)),
    progress,
    progressText,
    plot,
    error,
    el('div', { class: 'job-actions' }, cancel, remove),
  );
  return { root, link, state, progress, progressText, plot, error, cancel, remove };
}

function jobFacts({ request, createTime }) {
  const object = request.object.library ?? request.object.mesh?.name ?? 'mesh';
  const created = new Date(createTime).toLocaleString();
  return `${object} · ${request.frames} frames · ${request.mode} · seed ${request.seed} · ${created}`;
}

const SETTLED_LINES = {
  CANCELLED: () => 'cancelled',
  FAILED: () => 'failed',
  SUCCEEDED: (job) => `done in ${formatSeconds(job.result?.timings?.total_s)}`,
  QUEUED: (job) =>
    [`queued, ${job.queuePosition ?? 0} ahead`, job.startEstimateSeconds == null ? null : `starts in about ${formatSeconds(job.startEstimateSeconds)}`]
      .filter(Boolean)
      .join(' · '),
};

/** The line under the bar: the phase, segment, step, share and ETA while running. */
function progressLine(job, progress) {
  if (SETTLED_LINES[job.state]) return SETTLED_LINES[job.state](job);
  if (!progress?.phase) return job.state.toLowerCase();
  return [
    progress.phase,
    progress.segments > 1 ? `segment ${progress.segment + 1}/${progress.segments}` : null,
    `step ${progress.step}/${progress.steps}`,
    `${Math.round(progress.fraction * 100)}%`,
    `ETA ${formatSeconds(progress.etaSeconds)}`,
    progress.loss === null ? null : `loss ${formatNumber(progress.loss)}`,
  ]
    .filter(Boolean)
    .join(' · ');
}
