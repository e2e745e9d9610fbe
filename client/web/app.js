// app.js: the page's composition root. It makes the one HoidiniClient (same origin; the API key
// from localStorage), wires the form, the job list and the viewer together, routes `#jobs/<id>`
// (the selected job: highlighted in the list and shown in the viewer), asks for an API key when
// the server answers 401, and waits for a server that is still loading its model.
import { HoidiniClient } from './hoidini-client.js';
import { describeError } from './format.js';
import { JobForm } from './form.js';
import { JobList } from './jobs.js';
import { store } from './store.js';
import { Viewer } from './viewer.js';

const $ = (id) => document.getElementById(id);
const client = new HoidiniClient({ apiKey: store.apiKey() });

const jobs = new JobList($('job-list'), { client, onChange: jobChanged, reportError });
const viewer = new Viewer(
  {
    root: $('viewer'),
    canvas: $('viewer-canvas'),
    message: $('viewer-message'),
    play: $('play'),
    timeline: $('timeline'),
    frameLabel: $('frame-label'),
    contactLabel: $('contact-label'),
    speed: $('speed'),
    sampleSelect: $('sample-select'),
    downloadGlb: $('download-glb'),
    downloadJson: $('download-json'),
    result: $('result'),
  },
  { client, reportError },
);
const form = new JobForm($('job-form'), { client, onSubmitted: jobSubmitted, reportError });

/** Errors that belong to no field: a 401 opens the key form, the rest go to the status line. */
function reportError(error) {
  if (error?.httpStatus === 401) askForKey();
  else $('status').textContent = describeError(error);
}

function selectedJobId() {
  return location.hash.match(/^#jobs\/([a-z0-9][a-z0-9-]*)$/)?.[1] ?? null;
}

async function route() {
  const id = selectedJobId();
  jobs.select(id);
  viewer.show(id ? await jobs.open(id) : null);
}

function jobChanged(id, job) {
  if (id !== selectedJobId()) return;
  if (job) {
    viewer.show(job);
  } else {
    history.replaceState(null, '', location.pathname + location.search);
    route();
  }
}

function jobSubmitted(job) {
  jobs.add(job);
  location.hash = `#jobs/${job.id}`;
}

function askForKey() {
  const message = client.apiKey ? 'The server did not accept this key.' : 'This server needs an API key.';
  $('api-key').open = true;
  $('api-key-message').textContent = message;
  $('server-info').textContent = message;
  $('api-key-input').focus();
}

$('api-key-form').addEventListener('submit', (event) => {
  event.preventDefault();
  client.apiKey = $('api-key-input').value.trim();
  store.setApiKey(client.apiKey);
  $('api-key-message').textContent = '';
  $('api-key').open = false;
  start();
});

/** Loads what the page needs from the server; again after a new key or while the model loads. */
async function start() {
  $('status').textContent = '';
  try {
    const [info, objects] = await Promise.all([client.info(), client.listObjects()]);
    $('server-info').textContent = `hoidini-server ${info.version} · model ${info.model}`;
    form.setup(info, objects);
    await jobs.restore();
    await route();
  } catch (error) {
    if (error.reason !== 'NOT_READY') {
      reportError(error);
      return;
    }
    $('server-info').textContent = 'The server is loading its model…';
    setTimeout(start, (error.retryAfterSeconds ?? 5) * 1000);
  }
}

$('api-key-input').value = client.apiKey;
window.addEventListener('hashchange', route);
start();
