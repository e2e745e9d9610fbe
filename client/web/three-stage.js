// three-stage.js: the three.js setup both 3D views share (the form's scene preview and the sample
// viewer): renderer, lights, floor, camera with OrbitControls, resizing with the canvas, rendering on
// demand; and the conversion between the API's world (metres, Z up, the body facing +y) and the
// glTF frame the server's GLBs and three.js use (Y up, the body facing +z): (x, y, z) -> (-x, z, y),
// the rotation the GLBs' root nodes carry.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

/** An API world point [x, y, z] (Z up) as a three.js vector. */
export function fromWorld([x, y, z]) {
  return new THREE.Vector3(-x, z, y);
}

/** A three.js vector as an API world point [x, y, z] (Z up). */
export function toWorld(v) {
  return [-v.x, v.z, v.y];
}

/** The API world's (x, y, z) lengths of a box as three.js box dimensions. */
export function worldSize([x, y, z]) {
  return new THREE.Vector3(x, z, y);
}

export class Stage {
  /**
   * Draws `scene` on `canvas` whenever requestRender() is called or the camera moves. Before each
   * frame it calls `update(dtSeconds)`; when that returns true, the next frame follows (playback).
   * The drawing buffer is preserved so that the canvas's pixels can be read back (tests, toDataURL).
   */
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xf2f3f5);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x777777, 2.0));
    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.position.set(2, 4, 3);
    this.scene.add(sun, floor());
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.02, 50);
    this.camera.position.set(1.6, 1.6, 2.4);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(0, 0.8, 0.4);
    this.controls.update();
    this.controls.addEventListener('change', () => this.requestRender());
    this.update = null;
    this.frameRequested = false;
    this.lastTime = null;
    new ResizeObserver(() => this.resize()).observe(canvas);
    this.resize();
  }

  /** Points the camera at `box` (three.js coordinates) from the front right, a little above. */
  frame(box) {
    const center = box.getCenter(new THREE.Vector3());
    const radius = box.getSize(new THREE.Vector3()).length() / 2;
    const distance = (0.8 * radius) / Math.sin(THREE.MathUtils.degToRad(this.camera.fov / 2));
    const direction = new THREE.Vector3(-0.55, 0.45, 1).normalize();
    this.camera.position.copy(center).addScaledVector(direction, distance);
    this.controls.target.copy(center);
    this.controls.update();
    this.requestRender();
  }

  requestRender() {
    if (this.frameRequested) return;
    this.frameRequested = true;
    requestAnimationFrame((now) => this.#draw(now));
  }

  #draw(now) {
    this.frameRequested = false;
    const dt = this.lastTime === null ? 0 : Math.min((now - this.lastTime) / 1000, 0.1);
    const again = this.update?.(dt) === true;
    this.lastTime = again ? now : null;
    this.renderer.render(this.scene, this.camera);
    if (again) this.requestRender();
  }

  resize() {
    const { clientWidth: width, clientHeight: height } = this.canvas;
    if (width === 0 || height === 0) return;
    this.renderer.setSize(width, height, false);
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }
}

/** A 6 m floor at height 0 with a 0.5 m grid. */
function floor() {
  const group = new THREE.Group();
  const plane = new THREE.Mesh(
    new THREE.PlaneGeometry(6, 6),
    new THREE.MeshStandardMaterial({ color: 0xdcdde0, roughness: 1 }),
  );
  plane.rotation.x = -Math.PI / 2;
  plane.name = 'floor';
  const grid = new THREE.GridHelper(6, 12, 0xaaaaaa, 0xc4c4c4);
  grid.position.y = 0.001;
  group.add(plane, grid);
  return group;
}
