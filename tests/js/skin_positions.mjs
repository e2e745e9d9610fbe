// node skin_positions.mjs FILE.glb TIME_S VERTEX_IDS -> the world positions three.js computes for
// the given body vertices (comma-separated ids) at TIME_S of the first animation, and the world
// position of the object node, as JSON. This is how a glTF viewer will play the file.
import { readFileSync } from 'node:fs';
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

const [file, time, ids] = process.argv.slice(2);
const buf = readFileSync(file);
const arrayBuffer = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
const gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(arrayBuffer, '', resolve, reject));
const mixer = new THREE.AnimationMixer(gltf.scene);
mixer.clipAction(gltf.animations[0]).play();
mixer.setTime(Number(time));
gltf.scene.updateMatrixWorld(true);

let skinned = null, object = null;
gltf.scene.traverse((o) => {
  if (o.isSkinnedMesh) skinned = o;
  if (o.name === 'object' || (o.isMesh && !o.isSkinnedMesh)) object = object ?? o;
});
const v = new THREE.Vector3();
const positions = ids.split(',').map(Number).map((i) => {
  skinned.getVertexPosition(i, v);
  v.applyMatrix4(skinned.matrixWorld);
  return [v.x, v.y, v.z];
});
let objectPosition = null;
if (object) {
  const p = new THREE.Vector3();
  object.getWorldPosition(p);
  objectPosition = [p.x, p.y, p.z];
}
console.log(JSON.stringify({ positions, bones: skinned.skeleton.bones.length, duration: gltf.animations[0].duration, objectPosition }));
