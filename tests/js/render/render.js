// Renders frames of a GLB's first animation into one contact sheet (a grid of cells, each the same
// camera at another time), then sets window.ready. Query: ?glb=URL&cols=4&rows=2&w=320&h=360&view=front
// (view: front, the front-right a little above; side, from the body's right at hip height: the legs;
// hand, a close-up that follows the object from the front-right: the grasp).
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

const q = new URLSearchParams(location.search);
const cols = Number(q.get('cols') ?? 4), rows = Number(q.get('rows') ?? 2);
const cw = Number(q.get('w') ?? 320), ch = Number(q.get('h') ?? 360);

const gltf = await new GLTFLoader().loadAsync(q.get('glb'));
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf4f4f4);
scene.add(gltf.scene);
scene.add(new THREE.HemisphereLight(0xffffff, 0x666666, 2.0));
const sun = new THREE.DirectionalLight(0xffffff, 2.0);
sun.position.set(2, 4, 3);
scene.add(sun);
const floor = new THREE.Mesh(new THREE.PlaneGeometry(6, 6), new THREE.MeshStandardMaterial({ color: 0xdddddd }));
floor.rotation.x = -Math.PI / 2;
scene.add(floor);
gltf.scene.traverse((o) => { if (o.isSkinnedMesh) o.frustumCulled = false; });

const clip = gltf.animations[0];
const mixer = new THREE.AnimationMixer(gltf.scene);
mixer.clipAction(clip).play();

// Frame the whole motion: the bounds of the scene over the sampled times.
const n = cols * rows;
// The last just before the end: the mixer repeats the clip, so setTime(duration) is the first frame.
const times = Array.from({ length: n }, (_, i) => Math.min((clip.duration * i) / Math.max(n - 1, 1), clip.duration - 1e-4));
const box = new THREE.Box3();
for (const t of times) {
  mixer.setTime(t);
  gltf.scene.updateMatrixWorld(true);
  gltf.scene.traverse((o) => { if (o.isMesh) box.union(new THREE.Box3().setFromObject(o, true)); });
}
const center = box.getCenter(new THREE.Vector3());
const size = box.getSize(new THREE.Vector3()).length();
// The body faces +Z in glTF: look from the front-right, a little above, or from its right side.
const view = q.get('view') ?? 'front';
if (!['front', 'side', 'hand'].includes(view)) throw new Error(`view must be front, side or hand, not ${view}`);
const from = (view === 'side' ? new THREE.Vector3(1.0, 0.08, 0.12) : new THREE.Vector3(0.55, 0.35, 1.0)).normalize();
const camera = new THREE.PerspectiveCamera(35, cw / ch, 0.02, 50);
// The object: the animated mesh that is not the skinned body (the table is static).
const animated = new Set(clip.tracks.map((t) => t.name.split('.')[0]));
const object = gltf.scene.children.find((o) => o.isMesh && !o.isSkinnedMesh && animated.has(o.name));
if (view === 'hand' && !object) throw new Error('view hand: the GLB has no animated object');
// Where the camera is at the current time: the whole motion framed once, or close on the object.
function aim() {
  let at = center, distance = size * 1.45;
  if (view === 'hand') {
    const b = new THREE.Box3().setFromObject(object, true);
    at = b.getCenter(new THREE.Vector3());
    distance = Math.max(0.45, 3.5 * b.getSize(new THREE.Vector3()).length());
  }
  camera.position.copy(at).addScaledVector(from, distance);
  camera.lookAt(at);
}

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(cols * cw, rows * ch);
renderer.setScissorTest(true);
const sheet = document.getElementById('sheet');
sheet.appendChild(renderer.domElement);
times.forEach((t, i) => {
  const x = (i % cols) * cw, y = Math.floor(i / cols) * ch;
  mixer.setTime(t);
  gltf.scene.updateMatrixWorld(true);
  aim();
  renderer.setViewport(x, rows * ch - y - ch, cw, ch);
  renderer.setScissor(x, rows * ch - y - ch, cw, ch);
  renderer.render(scene, camera);
  const label = document.createElement('div');
  label.className = 'label';
  label.style.left = `${x}px`;
  label.style.top = `${y}px`;
  label.textContent = `t = ${t.toFixed(2)} s`;
  sheet.appendChild(label);
});
window.ready = true;
