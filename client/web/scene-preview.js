// scene-preview.js: the form's 3D view of the scene a job runs in, and its goal picker. It shows the
// canonical scene (docs/file-formats.md#scene-file: the 1.0 x 0.6 m table centred 0.65 m ahead of
// the body, the object resting 0.17 m right and 0.44 m ahead), the table at the form's height, the
// chosen object (a library GLB, or an uploaded mesh's bounding box) and a stand-in for the body.
// A click on the table top or the floor calls onPick(translation): the object frame's world
// translation (metres, Z up: a goal's `translation`) that stands the object on the clicked point.
// setGoal() shows a goal as a ghost of the object there.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { Stage, fromWorld, toWorld, worldSize } from './three-stage.js';

const TABLE = { center: [0, 0.65], size: [1.0, 0.6], height: 0.75, thickness: 0.04 };
const OBJECT_SPOT = [0.17, 0.44];
const CLICK_SLOP_PX = 5; // a pointer that moved more than this orbited the camera: no pick

export class ScenePreview {
  constructor(canvas, { onPick }) {
    this.stage = new Stage(canvas);
    this.onPick = onPick;
    this.tableHeight = TABLE.height;
    this.table = tableModel();
    this.object = new THREE.Group(); // the object's frame; its children are in mesh coordinates
    this.ghost = new THREE.Group();
    this.goal = null;
    this.restOffset = [0, 0, 0]; // object frame to its bottom centre, in the world's axes
    this.shown = 0; // counts the objects asked for, so that a slow GLB does not replace a newer one
    this.stage.scene.add(this.table, this.object, this.ghost, bodyStandIn());
    this.#placeTable();
    this.stage.frame(new THREE.Box3().setFromObject(this.table).expandByPoint(new THREE.Vector3(0, 1.7, 0)));
    this.#listenForPicks(canvas);
  }

  /** Shows a library object's GLB (an ArrayBuffer of GET /v1/objects/{name}.glb). */
  async showLibraryObject(glb) {
    const shown = ++this.shown;
    const gltf = await new GLTFLoader().parseAsync(glb, '');
    if (shown === this.shown) this.#setObject(gltf.scene); // unless another object came meanwhile
  }

  /** Shows an uploaded mesh as its bounding box (the description POST /v1/meshes returned). */
  showMeshBounds({ boundsMin, boundsMax }) {
    const size = worldSize(boundsMax.map((v, i) => v - boundsMin[i]));
    const box = new THREE.LineSegments(
      new THREE.EdgesGeometry(new THREE.BoxGeometry(size.x, size.y, size.z)),
      new THREE.LineBasicMaterial({ color: 0x2a5db0 }),
    );
    box.position.copy(fromWorld(boundsMin.map((v, i) => (v + boundsMax[i]) / 2)));
    this.shown += 1;
    this.#setObject(box);
  }

  /** Shows no object (an upload is still to come). */
  clearObject() {
    this.shown += 1;
    this.object.clear();
    this.ghost.clear();
    this.restOffset = [0, 0, 0];
    this.stage.requestRender();
  }

  /** The table top's height in metres; null for the canonical 0.75 m. */
  setTableHeight(height) {
    this.tableHeight = height ?? TABLE.height;
    this.#placeTable();
    this.#placeObject();
  }

  /** Shows the goal translation [x, y, z] (world, Z up) as a ghost of the object; null hides it. */
  setGoal(translation) {
    this.goal = translation;
    this.#placeGhost();
  }

  #setObject(model) {
    const box = new THREE.Box3().setFromObject(model); // before adding: in mesh coordinates
    this.object.clear();
    this.object.add(model);
    const [cx, cy] = toWorld(box.getCenter(new THREE.Vector3()));
    this.restOffset = [-cx, -cy, -box.min.y];
    this.ghost.clear();
    this.ghost.add(ghostOf(model));
    this.#placeObject();
  }

  #placeTable() {
    this.table.scale.y = this.tableHeight / TABLE.height;
    this.stage.requestRender();
  }

  #placeObject() {
    const spot = [...OBJECT_SPOT, this.tableHeight];
    this.object.position.copy(fromWorld(spot.map((v, i) => v + this.restOffset[i])));
    this.#placeGhost();
  }

  #placeGhost() {
    this.ghost.visible = this.goal !== null;
    if (this.goal) this.ghost.position.copy(fromWorld(this.goal));
    this.stage.requestRender();
  }

  #listenForPicks(canvas) {
    let down = null;
    canvas.addEventListener('pointerdown', (e) => {
      down = [e.clientX, e.clientY];
    });
    canvas.addEventListener('pointerup', (e) => {
      if (down && Math.hypot(e.clientX - down[0], e.clientY - down[1]) <= CLICK_SLOP_PX) this.#pick(e);
      down = null;
    });
  }

  #pick(event) {
    const rect = this.stage.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(
      ((event.clientX - rect.left) / rect.width) * 2 - 1,
      -((event.clientY - rect.top) / rect.height) * 2 + 1,
    );
    const raycaster = new THREE.Raycaster();
    raycaster.setFromCamera(ndc, this.stage.camera);
    const targets = [this.table.getObjectByName('top'), this.stage.scene.getObjectByName('floor')];
    const hit = raycaster.intersectObjects(targets, false)[0];
    if (!hit) return;
    const point = toWorld(hit.point).map((v, i) => v + this.restOffset[i]);
    this.onPick(point.map((v) => Math.round(v * 1000) / 1000));
  }
}

/** The canonical table, modelled at the canonical height (scale.y sets another). */
function tableModel() {
  const { center, size, height, thickness } = TABLE;
  const material = new THREE.MeshStandardMaterial({ color: 0x9a7350, roughness: 0.8 });
  const group = new THREE.Group();
  const topSize = worldSize([size[0], size[1], thickness]);
  const top = new THREE.Mesh(new THREE.BoxGeometry(topSize.x, topSize.y, topSize.z), material);
  top.name = 'top';
  top.position.copy(fromWorld([center[0], center[1], height - thickness / 2]));
  group.add(top);
  for (const sx of [-1, 1]) {
    for (const sy of [-1, 1]) {
      const leg = new THREE.Mesh(new THREE.BoxGeometry(0.04, height - thickness, 0.04), material);
      leg.position.copy(
        fromWorld([
          center[0] + sx * (size[0] / 2 - 0.04),
          center[1] + sy * (size[1] / 2 - 0.04),
          (height - thickness) / 2,
        ]),
      );
      group.add(leg);
    }
  }
  return group;
}

/** A translucent capsule where the body stands at the start (the origin, 1.7 m tall). */
function bodyStandIn() {
  const capsule = new THREE.Mesh(
    new THREE.CapsuleGeometry(0.17, 1.36, 4, 16),
    new THREE.MeshStandardMaterial({ color: 0xc9a08a, transparent: true, opacity: 0.45 }),
  );
  capsule.position.y = 0.85;
  return capsule;
}

/** A copy of `model` drawn in a translucent green: the object at its goal. */
function ghostOf(model) {
  const ghost = model.clone(true);
  const material = new THREE.MeshBasicMaterial({ color: 0x2f9e44, transparent: true, opacity: 0.5 });
  ghost.traverse((node) => {
    if (node.isMesh || node.isLineSegments) node.material = material;
  });
  return ghost;
}
