// Skinned positions of a .glb as three.js poses them (GLTFLoader + AnimationMixer), for
// tests/test_pose_graph.py to compare with rigcheck's pose.
//
//   node scripts/three_pose.mjs ASSET.glb TIME OUT.bin [CLIP]   (CLIP: animation index, default 0)
//   node scripts/three_pose.mjs --probe                         (exit 0 when three.js can be imported)
//
// three.js is found as the npm package `three` resolvable from this folder, or in the folder named
// by THREE_DIR (the package's root, e.g. node_modules/three). OUT.bin receives float32 x, y, z of
// every vertex of every skinned mesh, in world space, meshes in glTF node order (then primitive
// order): the order of rigcheck's Asset.meshes. No DOM: the .glb is parsed from an ArrayBuffer (a
// file with textures would need an image loader; it is not needed for positions).
import { readFileSync, writeFileSync } from "node:fs";
import { pathToFileURL } from "node:url";
import path from "node:path";

async function importThree() {
  const dir = process.env.THREE_DIR;
  if (dir) {
    const root = pathToFileURL(path.resolve(dir) + "/").href;
    const THREE = await import(root + "build/three.module.js");
    const { GLTFLoader } = await import(root + "examples/jsm/loaders/GLTFLoader.js");
    return { THREE, GLTFLoader };
  }
  const THREE = await import("three");
  const { GLTFLoader } = await import("three/examples/jsm/loaders/GLTFLoader.js");
  return { THREE, GLTFLoader };
}

const args = process.argv.slice(2);
const { THREE, GLTFLoader } = await importThree();
if (args[0] === "--probe") {
  console.log(THREE.REVISION);
  process.exit(0);
}
const [file, timeArg, out, clipArg] = args;
const bytes = readFileSync(file);
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(buffer, "", resolve, reject));
const scene = gltf.scene;
const clip = gltf.animations[Number(clipArg ?? 0)];
if (clip) {
  const mixer = new THREE.AnimationMixer(scene);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  mixer.setTime(Number(timeArg));
}
scene.updateMatrixWorld(true);
const meshes = [];
scene.traverse((o) => {
  if (o.isSkinnedMesh) {
    const assoc = gltf.parser.associations.get(o) ?? {};
    meshes.push({ mesh: o, node: assoc.nodes ?? -1, primitive: assoc.primitives ?? 0 });
  }
});
meshes.sort((a, b) => a.node - b.node || a.primitive - b.primitive);
const chunks = [];
const v = new THREE.Vector3();
for (const { mesh } of meshes) {
  mesh.skeleton.update();
  const n = mesh.geometry.attributes.position.count;
  const arr = new Float32Array(3 * n);
  for (let i = 0; i < n; i++) {
    mesh.getVertexPosition(i, v); // skinned, in the mesh's local space
    v.applyMatrix4(mesh.matrixWorld);
    arr[3 * i] = v.x;
    arr[3 * i + 1] = v.y;
    arr[3 * i + 2] = v.z;
  }
  chunks.push(Buffer.from(arr.buffer));
}
writeFileSync(out, Buffer.concat(chunks));
console.log(`${meshes.length} skinned meshes, three.js r${THREE.REVISION}`);
