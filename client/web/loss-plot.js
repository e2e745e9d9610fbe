// loss-plot.js: the DNO loss over the steps of a job, drawn on a small canvas without a library.
// drawLossPlot(canvas, points, total): points are {done, loss, phase} from the job's progress
// events (`done` counts steps over every phase, out of `total`); the loss axis is logarithmic
// (phases differ by orders of magnitude) and each phase has its own colour. The canvas's
// aria-label says the latest value.
import { formatNumber } from './format.js';

const PHASE_COLOURS = {
  phase1: '#2a5db0',
  phase2: '#c2410c',
  phase3: '#2f9e44',
  single: '#7c3aed',
  guidance: '#7c3aed',
};
const PAD = { left: 44, right: 8, top: 8, bottom: 18 };

export function drawLossPlot(canvas, points, total) {
  const ctx = sizeCanvas(canvas);
  const { width, height } = canvas.getBoundingClientRect();
  ctx.clearRect(0, 0, width, height);
  if (points.length === 0) return;
  const losses = points.map((p) => Math.log10(Math.max(p.loss, 1e-12)));
  const [lo, hi] = paddedRange(Math.min(...losses), Math.max(...losses));
  const x = (done) => PAD.left + ((width - PAD.left - PAD.right) * done) / Math.max(total, 1);
  const y = (log) => PAD.top + ((height - PAD.top - PAD.bottom) * (hi - log)) / (hi - lo);
  drawAxes(ctx, width, height, lo, hi);
  points.forEach((p, i) => {
    if (i === 0 || points[i - 1].phase !== p.phase) {
      ctx.beginPath();
      ctx.strokeStyle = PHASE_COLOURS[p.phase] ?? '#333';
      ctx.moveTo(x(p.done), y(losses[i]));
    } else {
      ctx.lineTo(x(p.done), y(losses[i]));
    }
    if (i === points.length - 1 || points[i + 1].phase !== p.phase) ctx.stroke();
  });
  const last = points[points.length - 1];
  canvas.setAttribute(
    'aria-label',
    `DNO loss: ${formatNumber(last.loss)} at step ${last.done} of ${total} (${last.phase})`,
  );
}

/** Matches the canvas's pixels to its CSS size; returns a context drawing in CSS pixels. */
function sizeCanvas(canvas) {
  const { width, height } = canvas.getBoundingClientRect();
  const ratio = window.devicePixelRatio || 1;
  canvas.width = Math.round(width * ratio);
  canvas.height = Math.round(height * ratio);
  const ctx = canvas.getContext('2d');
  ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
  ctx.lineWidth = 1.5;
  return ctx;
}

function paddedRange(lo, hi) {
  const pad = Math.max((hi - lo) * 0.1, 0.05);
  return [lo - pad, hi + pad];
}

/** The frame and the two loss labels at the ends of the axis. */
function drawAxes(ctx, width, height, lo, hi) {
  ctx.strokeStyle = '#999';
  ctx.strokeRect(PAD.left, PAD.top, width - PAD.left - PAD.right, height - PAD.top - PAD.bottom);
  ctx.fillStyle = '#555';
  ctx.font = '10px system-ui, sans-serif';
  ctx.textAlign = 'right';
  ctx.fillText(formatNumber(10 ** hi, 2), PAD.left - 4, PAD.top + 8);
  ctx.fillText(formatNumber(10 ** lo, 2), PAD.left - 4, height - PAD.bottom);
  ctx.textAlign = 'left';
  ctx.fillText('loss (log) over steps', PAD.left + 4, height - 5);
}
