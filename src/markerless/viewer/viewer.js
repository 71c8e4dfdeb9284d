// The page of `markerless view RESULT` (pipeline/view_pipeline.h writes the data it reads).
//
// Data (the JSON in <script id="markerless-data">), every position in glTF axes (+Y up, metres):
//   title, frame_rate_hz, frames [capture frame indices], glb (base64 of the animated body,
//   io/result_exports.h), joint_names, truth [frame][joint][x,y,z] | null, errors_mm [frame] |
//   null (mean 15-joint error per frame), cameras [{name, centre [3], corners [4][3]}] (the image
//   corners' rays cut at 0.4 m: a frustum).
// The page logs "markerless-viewer: ready N frames in T ms" once the first frame is drawn and
// "markerless-viewer: error ..." for any error, which the headless test reads from the console.
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const started = performance.now();
window.addEventListener('error', (event) => console.log(`markerless-viewer: error ${event.message}`));
window.addEventListener('unhandledrejection', (event) =>
  console.log(`markerless-viewer: error ${event.reason}`));

const data = JSON.parse(document.getElementById('markerless-data').textContent);
const frameCount = data.frames.length;

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
const view = document.getElementById('view');
renderer.setSize(view.clientWidth, view.clientHeight);
view.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x20242a);
scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 2.0));
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(3, 6, 4);
scene.add(sun);

const camera = new THREE.PerspectiveCamera(40, view.clientWidth / view.clientHeight, 0.05, 200);
const controls = new OrbitControls(camera, renderer.domElement);

// Camera frusta: centre to each corner, and the corners' rectangle.
if (data.cameras.length > 0) {
  const points = [];
  for (const cam of data.cameras) {
    for (let i = 0; i < 4; ++i) {
      points.push(...cam.centre, ...cam.corners[i]);
      points.push(...cam.corners[i], ...cam.corners[(i + 1) % 4]);
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(points, 3));
  scene.add(new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color: 0x9ecae1 })));
}

// Ground truth: a dot per joint, moved every frame.
let truthPoints = null;
if (data.truth) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position',
                       new THREE.Float32BufferAttribute(new Float32Array(3 * data.joint_names.length), 3));
  truthPoints = new THREE.Points(
      geometry, new THREE.PointsMaterial({ color: 0x56b4e9, size: 0.06, depthTest: false }));
  truthPoints.renderOrder = 1;  // drawn over the body
  scene.add(truthPoints);
}

const slider = document.getElementById('frame');
slider.max = String(frameCount - 1);
const label = document.getElementById('label');
const playButton = document.getElementById('play');
let mixer = null, action = null, current = 0, playing = false, last = 0;

function setFrame(k) {
  current = Math.max(0, Math.min(frameCount - 1, k));
  slider.value = String(current);
  if (action) {
    action.time = current / data.frame_rate_hz;
    mixer.update(0);
  }
  if (truthPoints) {
    const position = truthPoints.geometry.attributes.position;
    data.truth[current].forEach((p, j) => {
      if (p) position.setXYZ(j, p[0], p[1], p[2]);
      else position.setXYZ(j, NaN, NaN, NaN);
    });
    position.needsUpdate = true;
  }
  const error = data.errors_mm ? data.errors_mm[current] : null;
  label.textContent = `frame ${data.frames[current]} (${current + 1} / ${frameCount})` +
      (error === null || error === undefined ? '' : ` — error ${error.toFixed(1)} mm`);
}

playButton.addEventListener('click', () => {
  playing = !playing;
  playButton.textContent = playing ? 'pause' : 'play';
});
document.getElementById('prev').addEventListener('click', () => setFrame(current - 1));
document.getElementById('next').addEventListener('click', () => setFrame(current + 1));
slider.addEventListener('input', () => setFrame(Number(slider.value)));
window.addEventListener('keydown', (event) => {
  if (event.key === 'ArrowLeft') setFrame(current - 1);
  if (event.key === 'ArrowRight') setFrame(current + 1);
  if (event.key === ' ') playButton.click();
});
window.addEventListener('resize', () => {
  camera.aspect = view.clientWidth / view.clientHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(view.clientWidth, view.clientHeight);
});

function animate(now) {
  if (playing && now - last >= 1000 / data.frame_rate_hz) {
    last = now;
    setFrame(current + 1 < frameCount ? current + 1 : 0);
  }
  controls.update();
  renderer.render(scene, camera);
  requestAnimationFrame(animate);
}

const bytes = Uint8Array.from(atob(data.glb), (c) => c.charCodeAt(0));
new GLTFLoader().parse(bytes.buffer, '', (gltf) => {
  scene.add(gltf.scene);
  gltf.scene.traverse((node) => {
    if (node.isMesh) node.material = new THREE.MeshStandardMaterial({ color: 0xe69f00, roughness: 0.6 });
  });
  mixer = new THREE.AnimationMixer(gltf.scene);
  action = mixer.clipAction(gltf.animations[0]);
  action.play();
  action.paused = true;
  setFrame(0);
  // Frame the body at frame 0: look at its box from the front-right, a little above.
  const box = new THREE.Box3().setFromObject(gltf.scene);
  const centre = box.getCenter(new THREE.Vector3());
  const size = Math.max(box.getSize(new THREE.Vector3()).length(), 1.0);
  camera.position.set(centre.x + 0.9 * size, centre.y + 0.4 * size, centre.z + 1.4 * size);
  controls.target.copy(centre);
  const grid = new THREE.GridHelper(10, 20, 0x666666, 0x3a3a3a);
  grid.position.y = box.min.y;
  scene.add(grid);
  controls.update();
  renderer.render(scene, camera);
  console.log(`markerless-viewer: ready ${frameCount} frames in ${(performance.now() - started).toFixed(0)} ms`);
  requestAnimationFrame(animate);
}, (error) => console.log(`markerless-viewer: error ${error}`));
