// store.js: what the page keeps in localStorage between visits: the API key and the ids of the
// user's jobs (newest first). A browser without storage (private mode, quota) keeps nothing.

const KEY_API_KEY = 'hoidini.apiKey';
const KEY_JOB_IDS = 'hoidini.jobIds';
const MAX_JOB_IDS = 200;

function read(key, fallback) {
  try {
    const value = localStorage.getItem(key);
    return value === null ? fallback : JSON.parse(value);
  } catch {
    return fallback;
  }
}

function write(key, value) {
  try {
    localStorage.setItem(key, JSON.stringify(value));
  } catch {
    // storage unavailable: the page works for this visit only
  }
}

export const store = {
  apiKey: () => read(KEY_API_KEY, ''),
  setApiKey: (key) => write(KEY_API_KEY, key),
  jobIds: () => read(KEY_JOB_IDS, []),
  addJobId: (id) => write(KEY_JOB_IDS, [id, ...store.jobIds().filter((x) => x !== id)].slice(0, MAX_JOB_IDS)),
  removeJobId: (id) =>
    write(
      KEY_JOB_IDS,
      store.jobIds().filter((x) => x !== id),
    ),
};
