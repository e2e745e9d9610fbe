// format.js: how the page writes numbers, durations and errors for people.
import { HoidiniError } from './hoidini-client.js';

/** A number with `digits` significant digits (integers as they are); '—' for null. */
export function formatNumber(value, digits = 3) {
  if (value === null || value === undefined) return '—';
  if (typeof value !== 'number') return String(value);
  if (Number.isInteger(value)) return String(value);
  return Number(value.toPrecision(digits)).toString();
}

/** Seconds as "42 s", "3 min 5 s". */
export function formatSeconds(seconds) {
  if (seconds === null || seconds === undefined || !Number.isFinite(seconds)) return '—';
  const s = Math.round(seconds);
  return s < 60 ? `${s} s` : `${Math.floor(s / 60)} min ${s % 60} s`;
}

/** An error as one line: the server's message, then the field violations it did not already say. */
export function describeError(error) {
  if (!(error instanceof HoidiniError)) return String(error?.message ?? error);
  const extra = error.fieldViolations
    .filter((v) => !error.message.includes(v.description))
    .map((v) => `${v.field}: ${v.description}`);
  return [error.message, ...extra].join('; ');
}
