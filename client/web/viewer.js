// viewer.js: a finished job's samples in 3D. It loads a sample's GLB (body, object and table; the
// floor is the stage's) and its animation JSON, plays the motion (play/pause, a timeline to scrub,
// the speed), switches between the job's samples, marks the contact anchors that are on in the
// current frame (`contacts.on`) at their body vertices (`contacts.anchor_vertices`, when the JSON
// has them), shows the result (result-panel.js) and saves the GLB and JSON. Keys on the viewer:
// space plays or pauses, arrows step a frame. The section's data-state is empty, loading, ready or
// error (what tests wait for).
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { saveBlob, el } from './dom.js';
import { describeError } from './format.js';
import { renderResult } from './result-panel.js';
import { Stage } from './three-stage.js';

const ANCHOR_RADIUS_M = 0.014;
const TYPING_TARGETS = new Set(['BUTTON', 'SELECT', 'TEXTAREA', 'A']);

export class Viewer {
  /**
   * `ui`: the section's elements: {root, canvas, message, play, timeline, frameLabel, contactLabel,
   * speed, sampleSelect, downloadGlb, downloadJson, result}.
   */
  constructor(ui, { client, reportError }) {
    this.ui = ui;
    this.client = client;
    this.reportError = reportError;
    this.stage = new Stage(ui.canvas);
    this.stage.update = (dt) => this.#advance(dt);
    this.job = null;
    this.loaded = null; // {key, gltf, mixer, duration, animation, skinned, anchors, blobs}
    this.loadCount = 0; // tells a superseded load that it is one
    this.time = 0;
    this.playing = false;
    this.#wireControls();
    this.#setState('empty', 'Submit a job, or choose a finished one in the list.');
  }

  /** Shows `job`: its samples when it SUCCEEDED, else a line about its state; null clears. */
  show(job) {
    const same =
      job &&
      this.job?.id === job.id &&
      this.job.state === job.state &&
      this.ui.root.dataset.state !== 'error';
    this.job = job;
    if (same) return;
    if (!job) {
      this.#unload();
      this.#setState('empty', 'Submit a job, or choose a finished one in the list.');
    } else if (job.state !== 'SUCCEEDED') {
      this.#unload();
      this.#setState(
        'empty',
        job.done ? `This job ended ${job.state}.` : 'The result appears here when the job is done.',
      );
    } else {
      this.#fillSampleSelect(job.result.samples);
      this.#load(job, job.result.samples[0]);
    }
  }

  async #load(job, sample) {
    const count = ++this.loadCount;
    const key = sample.name.replace(/^sample_/, '');
    this.pause();
    this.#setState('loading', `Loading ${sample.name}…`);
    try {
      const [glb, json] = await Promise.all([
        this.client.downloadSample(job.id, key, 'glb'),
        this.client.downloadSample(job.id, key, 'json'),
      ]);
      const [gltf, animation] = await Promise.all([
        new GLTFLoader().parseAsync(await glb.arrayBuffer(), ''),
        json.text().then(JSON.parse),
      ]);
      if (count !== this.loadCount) return;
      this.#unload();
      this.#present({ key, gltf, animation, blobs: { glb, json } });
      renderResult(this.ui.result, job, sample, animation);
      this.#setState('ready', '');
      this.play();
    } catch (error) {
      if (count !== this.loadCount) return;
      this.#setState('error', `The sample could not be shown: ${describeError(error)}`);
      this.reportError(error);
    }
  }

  #present({ key, gltf, animation, blobs }) {
    const clip = gltf.animations[0];
    const mixer = new THREE.AnimationMixer(gltf.scene);
    const action = mixer.clipAction(clip);
    action.setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;
    action.play();
    let skinned = null;
    gltf.scene.traverse((node) => {
      if (node.isSkinnedMesh) {
        skinned = node;
        node.frustumCulled = false;
      }
    });
    const anchors = anchorMarkers(animation.contacts);
    this.stage.scene.add(gltf.scene, anchors);
    this.loaded = { key, gltf, mixer, duration: clip.duration, animation, skinned, anchors, blobs };
    this.ui.timeline.max = String(animation.frames - 1);
    this.#seek(0);
    this.stage.frame(new THREE.Box3().setFromObject(gltf.scene, true));
  }

  #unload() {
    this.pause();
    if (!this.loaded) return;
    const { gltf, anchors } = this.loaded;
    this.stage.scene.remove(gltf.scene, anchors);
    for (const root of [gltf.scene, anchors]) {
      root.traverse((node) => {
        node.geometry?.dispose();
        node.material?.dispose?.();
      });
    }
    this.loaded = null;
    this.ui.result.replaceChildren();
    this.ui.contactLabel.textContent = '';
    this.stage.requestRender();
  }

  play() {
    if (!this.loaded) return;
    if (this.time >= this.loaded.duration) this.time = 0;
    this.playing = true;
    this.#showPlaying();
    this.stage.requestRender();
  }

  pause() {
    this.playing = false;
    this.#showPlaying();
  }

  toggle() {
    if (this.playing) this.pause();
    else this.play();
  }

  /** The stage's per-frame update: moves the time on while playing (looping at the end). */
  #advance(dt) {
    if (!this.playing || !this.loaded) return false;
    const speed = Number(this.ui.speed.value);
    this.#apply((this.time + dt * speed) % (this.loaded.duration || 1));
    return true;
  }

  /** Jumps to a frame. */
  #seek(frame) {
    this.#apply(frame / this.loaded.animation.fps);
    this.stage.requestRender();
  }

  /** Poses the scene at `time` (seconds): the mixer, the anchors, the timeline. */
  #apply(time) {
    const { mixer, gltf, animation } = this.loaded;
    this.time = Math.min(Math.max(time, 0), this.loaded.duration);
    mixer.setTime(this.time);
    gltf.scene.updateMatrixWorld(true);
    const frame = Math.min(Math.round(this.time * animation.fps), animation.frames - 1);
    this.#placeAnchors(frame);
    this.ui.timeline.value = String(frame);
    this.ui.frameLabel.textContent = `${frame} / ${animation.frames - 1}`;
  }

  #placeAnchors(frame) {
    const { animation, skinned, anchors } = this.loaded;
    const vertices = animation.contacts?.anchor_vertices;
    const on = animation.contacts?.on?.[frame];
    anchors.children.forEach((marker, a) => {
      marker.visible = Boolean(on?.[a] && vertices && skinned);
      if (!marker.visible) return;
      skinned.getVertexPosition(vertices[a], marker.position);
      marker.position.applyMatrix4(skinned.matrixWorld);
    });
    const count = on ? on.filter(Boolean).length : 0;
    this.ui.contactLabel.textContent = `${count} contact ${count === 1 ? 'anchor' : 'anchors'} on`;
  }

  #fillSampleSelect(samples) {
    this.ui.sampleSelect.replaceChildren(
      ...samples.map((s, i) => el('option', { value: i }, sampleLabel(s))),
    );
  }

  #wireControls() {
    const { root, play, timeline, sampleSelect, downloadGlb, downloadJson, canvas } = this.ui;
    play.addEventListener('click', () => this.toggle());
    timeline.addEventListener('input', () => {
      if (!this.loaded) return;
      this.pause();
      this.#seek(Number(timeline.value));
    });
    sampleSelect.addEventListener('change', () =>
      this.#load(this.job, this.job.result.samples[Number(sampleSelect.value)]),
    );
    downloadGlb.addEventListener('click', () => this.#save('glb'));
    downloadJson.addEventListener('click', () => this.#save('json'));
    root.addEventListener('keydown', (event) => this.#onKey(event, canvas));
  }

  #onKey(event, canvas) {
    if (!this.loaded || event.target.isContentEditable) return;
    const typing =
      TYPING_TARGETS.has(event.target.tagName) ||
      (event.target.tagName === 'INPUT' && event.target.type !== 'range');
    if (event.key === ' ' && !typing) {
      event.preventDefault();
      this.toggle();
    } else if (event.target === canvas && (event.key === 'ArrowLeft' || event.key === 'ArrowRight')) {
      event.preventDefault();
      this.#step(event.key === 'ArrowRight' ? 1 : -1);
    }
  }

  /** Pauses and moves `delta` frames, within the clip. */
  #step(delta) {
    this.pause();
    const frame = Number(this.ui.timeline.value) + delta;
    this.#seek(Math.min(Math.max(frame, 0), this.loaded.animation.frames - 1));
  }

  #save(format) {
    if (!this.loaded) return;
    saveBlob(this.loaded.blobs[format], `${this.job.id}_sample_${this.loaded.key}.${format}`);
  }

  #showPlaying() {
    this.ui.play.textContent = this.playing ? 'Pause' : 'Play';
    this.ui.play.setAttribute('aria-pressed', String(this.playing));
  }

  #setState(state, message) {
    this.ui.root.dataset.state = state;
    this.ui.message.textContent = message;
    this.ui.message.hidden = message === '';
    const { play, timeline, speed, downloadGlb, downloadJson, sampleSelect } = this.ui;
    const ready = state === 'ready';
    for (const control of [play, timeline, speed, downloadGlb, downloadJson]) control.disabled = !ready;
    sampleSelect.disabled = !ready || sampleSelect.options.length < 2;
  }
}

/** One small sphere per contact anchor (60), hidden until the anchor is on. */
function anchorMarkers(contacts) {
  const group = new THREE.Group();
  const geometry = new THREE.SphereGeometry(ANCHOR_RADIUS_M, 12, 8);
  const material = new THREE.MeshBasicMaterial({
    color: 0xe03131,
    depthTest: false,
    transparent: true,
    opacity: 0.9,
  });
  for (let a = 0; a < (contacts?.anchors ?? 0); a += 1) {
    const marker = new THREE.Mesh(geometry, material);
    marker.renderOrder = 1;
    marker.visible = false;
    group.add(marker);
  }
  return group;
}

/** "sample_0" -> "Sample 0", "sample_1_phase0" -> "Sample 1, phase 0". */
function sampleLabel({ name }) {
  const [, k, phase] = name.match(/^sample_(\d+)(?:_phase(\d))?$/) ?? [null, name, null];
  return phase === null || phase === undefined ? `Sample ${k}` : `Sample ${k}, phase ${phase}`;
}
