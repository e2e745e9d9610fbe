// form.js: the job form. It builds a generation request (docs/http-api.md, POST /v1/jobs) from the
// fields, leaving out the empty ones so that the server's defaults apply; uploads the user's own
// mesh through POST /v1/meshes as soon as it is chosen or dropped; shows the object in the scene
// preview, where a click sets the object goal; and shows each of the server's field violations at
// the field it names (the element whose data-field is the violation's field or the longest prefix of
// it), the rest above the submit button. onSubmitted(job) gets each accepted job; reportError(error)
// the errors that need the page (401: the API key).
import { el, uniqueId } from './dom.js';
import { describeError, formatNumber } from './format.js';
import { HoidiniError } from './hoidini-client.js';
import { ScenePreview } from './scene-preview.js';

const FPS = 20; // output frames per second (docs/http-api.md: `frames` at 20 fps)

/** Prompts the embedded model does well, with their objects: prompts whose checks pass at the
 * defaults (docs/results.md "Goals from the prompt and the release"), in prompt_set.json's wording. */
const EXAMPLES = [
  { prompt: 'lift the mug with the right hand', object: 'mug' },
  { prompt: 'pick up the water bottle, hold it up for a second, then put it down', object: 'bottle' },
  { prompt: 'Could you grab the bottle with your right hand, take a drink, and keep holding it?', object: 'bottle' },
  { prompt: 'tip out the water bottle', object: 'bottle' },
  { prompt: 'give the bottle a shake', object: 'bottle' },
  { prompt: 'put the cup a little further away', object: 'mug' },
  { prompt: 'have a look at the mug', object: 'mug' },
  { prompt: 'pass the ball from your right hand to your left', object: 'ball' },
];

export class JobForm {
  constructor(form, { client, onSubmitted, reportError }) {
    this.form = form;
    this.fields = form.elements;
    this.client = client;
    this.onSubmitted = onSubmitted;
    this.reportError = reportError;
    this.mesh = null; // the uploaded mesh's description
    this.meshFiles = null; // the files it came from (uploaded again when the units change)
    this.objectGlbs = new Map(); // library name -> Promise<ArrayBuffer>
    this.preview = new ScenePreview(form.querySelector('#preview'), { onPick: (t) => this.#setGoal(t) });
    this.#addErrorSlots();
    this.#wire();
    this.#showDuration();
  }

  /** Applies the server's limits and library (GET /v1/info, GET /v1/objects). */
  setup(info, objects) {
    const { limits } = info;
    this.fields.samples.max = limits.maxSamples;
    this.fields.steps1.max = this.fields.steps2.max = limits.maxDnoSteps;
    this.meshFormats = limits.meshFormats;
    // A textured OBJ comes with its MTL and images: the picker takes them together.
    this.fields.meshFile.accept = [...limits.meshFormats, 'mtl', 'png', 'jpg', 'jpeg'].map((f) => `.${f}`).join(',');
    this.form.querySelector('#mesh-formats').textContent = `(${limits.meshFormats.join(', ')})`;
    const previous = this.fields.library.value;
    this.fields.library.replaceChildren(
      ...objects.map((o) =>
        el('option', { value: o.name }, `${o.name}: ${o.description}${o.heldOut ? ' (held out)' : ''}`),
      ),
    );
    if (objects.some((o) => o.name === previous)) this.fields.library.value = previous;
    this.#examples(objects);
    this.#showObject();
  }

  #wire() {
    const f = this.fields;
    this.form.addEventListener('submit', (event) => {
      event.preventDefault();
      this.#submit();
    });
    for (const radio of f.objectSource) radio.addEventListener('change', () => this.#showObject());
    f.library.addEventListener('change', () => this.#showObject());
    f.meshFile.addEventListener('change', () => f.meshFile.files.length && this.#upload([...f.meshFile.files]));
    f.units.addEventListener('change', () => this.meshFiles && this.#upload(this.meshFiles));
    f.duration.addEventListener('input', () => this.#showDuration());
    f.durationUnit.addEventListener('change', () => this.#switchDurationUnit());
    f.tableHeight.addEventListener('input', () => this.preview.setTableHeight(this.#number('tableHeight')));
    for (const name of ['goalOn', 'goalX', 'goalY', 'goalZ']) {
      f[name].addEventListener('input', () => this.#showGoal());
    }
    this.#wireDropZone(this.form.querySelector('#drop-zone'));
  }

  #wireDropZone(zone) {
    zone.addEventListener('dragover', (event) => {
      event.preventDefault();
      zone.classList.add('dragging');
    });
    zone.addEventListener('dragleave', () => zone.classList.remove('dragging'));
    zone.addEventListener('drop', (event) => {
      event.preventDefault();
      zone.classList.remove('dragging');
      if (event.dataTransfer.files.length) this.#upload([...event.dataTransfer.files]);
    });
  }

  #examples(objects) {
    const names = new Set(objects.map((o) => o.name));
    const buttons = EXAMPLES.filter((e) => names.has(e.object)).map((example) =>
      el(
        'button',
        {
          type: 'button',
          class: 'example',
          onclick: () => {
            this.fields.prompt.value = example.prompt;
            this.fields.objectSource.value = 'library';
            this.fields.library.value = example.object;
            this.#showObject();
          },
        },
        example.prompt,
      ),
    );
    this.form.querySelector('#examples').replaceChildren(...buttons);
  }

  // ---- the object ----

  #usesMesh() {
    return this.fields.objectSource.value === 'mesh';
  }

  #showObject() {
    const mesh = this.#usesMesh();
    this.form.querySelector('[data-field="object.library"]').hidden = mesh;
    this.form.querySelector('#mesh-field').hidden = !mesh;
    if (!mesh) this.#showLibraryObject(this.fields.library.value);
    else if (this.mesh) this.preview.showMeshBounds(this.mesh);
    else this.preview.clearObject();
  }

  async #showLibraryObject(name) {
    if (!name) return; // the library is not loaded yet
    if (!this.objectGlbs.has(name)) {
      this.objectGlbs.set(
        name,
        this.client.downloadObject(name).then((blob) => blob.arrayBuffer()),
      );
    }
    try {
      const glb = await this.objectGlbs.get(name);
      if (this.fields.library.value === name && !this.#usesMesh()) await this.preview.showLibraryObject(glb);
    } catch (error) {
      this.objectGlbs.delete(name);
      this.reportError(error);
    }
  }

  // `files`: the mesh and, for a textured OBJ, its MTL and images (sent along as the mesh's files).
  async #upload(files) {
    const status = this.form.querySelector('#mesh-status');
    this.meshFiles = files;
    this.mesh = null;
    this.#setFieldError('object.meshId', '');
    const formats = new Set(this.meshFormats ?? []);
    const file = files.find((f) => formats.has(extensionOf(f.name))) ?? files[0];
    const companions = files.filter((f) => f !== file);
    status.textContent = `Uploading ${file.name}…`;
    try {
      const units = this.fields.units.value === 'auto' ? null : this.fields.units.value; // auto: the default
      const mesh = await this.client.uploadMesh(file, { units, files: companions });
      if (this.meshFiles !== files) return;
      this.mesh = mesh;
      status.textContent = meshSummary(file.name, mesh);
      this.#showObject();
    } catch (error) {
      if (this.meshFiles !== files) return;
      status.textContent = '';
      this.#setFieldError('object.meshId', describeError(error));
      if (error.httpStatus === 401) this.reportError(error);
    }
  }

  // ---- duration and goal ----

  #frames() {
    const value = this.#number('duration');
    if (value === null) return null;
    return Math.round(this.fields.durationUnit.value === 'seconds' ? value * FPS : value);
  }

  #showDuration() {
    const frames = this.#frames();
    const out = this.form.querySelector('#duration-frames');
    if (frames === null) out.textContent = '';
    else if (this.fields.durationUnit.value === 'seconds') out.textContent = `${frames} frames at ${FPS} fps`;
    else out.textContent = `${formatNumber(frames / FPS)} s at ${FPS} fps`;
  }

  #switchDurationUnit() {
    const value = this.#number('duration');
    if (value !== null) {
      const seconds = this.fields.durationUnit.value === 'seconds';
      this.fields.duration.value = seconds ? String(value / FPS) : String(Math.round(value * FPS));
    }
    this.#showDuration();
  }

  #setGoal(translation) {
    ['goalX', 'goalY', 'goalZ'].forEach((name, i) => {
      this.fields[name].value = String(translation[i]);
    });
    this.fields.goalOn.checked = true;
    this.#showGoal();
  }

  #goalTranslation() {
    const xyz = ['goalX', 'goalY', 'goalZ'].map((name) => this.#number(name));
    return this.fields.goalOn.checked && xyz.every((v) => v !== null) ? xyz : null;
  }

  #showGoal() {
    this.preview.setGoal(this.#goalTranslation());
  }

  // ---- the request ----

  #number(name) {
    const text = this.fields[name].value.trim();
    return text === '' ? null : Number(text);
  }

  #request() {
    const n = (name) => this.#number(name);
    const frames = this.#frames();
    const request = {
      prompt: this.fields.prompt.value,
      object: this.#usesMesh() ? { meshId: this.mesh?.id ?? null } : { library: this.fields.library.value },
      frames,
      samples: n('samples'),
      mode: this.fields.mode.value,
      seed: this.fields.seed.value.trim() || null,
      tableHeight: n('tableHeight'),
      guidance: n('guidance'),
      keepPhases: this.fields.keepPhases.checked || null,
      goals: this.#goals(frames),
      dno: withoutNulls({
        steps: pair(n('steps1'), n('steps2')),
        lr: pair(n('lr1'), n('lr2')),
        contactRefit: n('contactRefit'),
        graspRefine: n('graspRefine'),
        cgScale: n('cgScale'),
        contactCandidates: n('contactCandidates'),
        objectRest: this.fields.objectRest.value === '' ? null : this.fields.objectRest.value === 'true',
      }),
    };
    return withoutNulls(request);
  }

  /** The one goal of the form, at the last frame unless a frame is given; null when off. */
  #goals(frames) {
    if (!this.fields.goalOn.checked) return null;
    const frame = this.#number('goalFrame') ?? (frames === null ? null : frames - 1);
    const translation = ['goalX', 'goalY', 'goalZ'].map((name) => this.#number(name));
    return [{ frame, translation, quaternion: null }];
  }

  async #submit() {
    this.#clearErrors();
    if (this.#usesMesh() && !this.mesh) {
      this.#setFieldError(
        'object.meshId',
        'Choose or drop a mesh file first (it must upload without an error).',
      );
      return;
    }
    const button = this.form.querySelector('#submit');
    button.disabled = true;
    try {
      this.onSubmitted(await this.client.submitJob(this.#request()));
    } catch (error) {
      this.#showSubmitError(error);
    } finally {
      button.disabled = false;
    }
  }

  #showSubmitError(error) {
    if (!(error instanceof HoidiniError)) throw error;
    if (error.httpStatus === 401) this.reportError(error);
    const unplaced = error.fieldViolations.filter((v) => !this.#setFieldError(v.field, v.description));
    const lines = [error.message, ...unplaced.map((v) => `${v.field}: ${v.description}`)];
    this.form.querySelector('#form-error').textContent = lines.join(' — ');
    const firstInvalid = this.form.querySelector('[aria-invalid="true"]');
    firstInvalid?.focus();
  }

  // ---- errors at the fields ----

  /** Gives every [data-field] element an error line its controls are described by. */
  #addErrorSlots() {
    for (const wrapper of this.form.querySelectorAll('[data-field]')) {
      const slot = el('p', { class: 'field-error', id: uniqueId('error') });
      wrapper.append(slot);
      for (const control of wrapper.querySelectorAll('input, select, textarea')) {
        if (control.closest('[data-field]') !== wrapper) continue;
        const described = control.getAttribute('aria-describedby');
        control.setAttribute('aria-describedby', described ? `${described} ${slot.id}` : slot.id);
      }
    }
  }

  /** Shows `message` at the field named `field` (or its nearest named parent); false when none. */
  #setFieldError(field, message) {
    const wrapper = this.#wrapperOf(field);
    if (!wrapper) return false;
    const slot = wrapper.querySelector(':scope > .field-error');
    slot.textContent = message ? [slot.textContent, message].filter(Boolean).join(' ') : '';
    for (const control of wrapper.querySelectorAll('input, select, textarea')) {
      if (message) control.setAttribute('aria-invalid', 'true');
      else control.removeAttribute('aria-invalid');
    }
    return true;
  }

  #wrapperOf(field) {
    let best = null;
    for (const wrapper of this.form.querySelectorAll('[data-field]')) {
      const name = wrapper.dataset.field;
      const matches = field === name || field.startsWith(`${name}.`) || field.startsWith(`${name}[`);
      if (matches && (!best || name.length > best.dataset.field.length)) best = wrapper;
    }
    return best;
  }

  #clearErrors() {
    this.form.querySelector('#form-error').textContent = '';
    for (const slot of this.form.querySelectorAll('.field-error')) slot.textContent = '';
    for (const control of this.form.querySelectorAll('[aria-invalid]')) {
      control.removeAttribute('aria-invalid');
    }
  }
}

function pair(a, b) {
  return a === null && b === null ? null : [a, b];
}

/** `object` without its null keys; null when nothing is left. */
function withoutNulls(object) {
  const entries = Object.entries(object).filter(([, value]) => value !== null);
  return entries.length ? Object.fromEntries(entries) : null;
}

function meshSummary(fileName, mesh) {
  const size = mesh.sizeMetres.map((v) => formatNumber(v)).join(' × ');
  const note = mesh.unitsNote ? ` (${mesh.unitsNote})` : '';
  const counts = `${mesh.vertices} vertices, ${mesh.faces} faces`;
  const textures = mesh.textures ? `, ${mesh.textures} texture${mesh.textures > 1 ? 's' : ''}` : '';
  const plain = mesh.textureNotes?.length ? ` (${mesh.textureNotes.join('; ')})` : '';
  return `${fileName}: ${counts}, ${size} m, read in ${mesh.units}${note}${textures}${plain}`;
}

function extensionOf(name) {
  const dot = name.lastIndexOf('.');
  return dot < 0 ? '' : name.slice(dot + 1).toLowerCase();
}
