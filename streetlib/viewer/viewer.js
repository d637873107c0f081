// The viewer of streetlib.scene.write_viewer: the page's <script id="scene"> holds a binary glTF
// (base64); this shows it with orbit controls. Bundled once into viewer.min.js (build.sh).
import * as THREE from "three";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";

const bytes = Uint8Array.from(atob(document.getElementById("scene").textContent.trim()), (c) => c.charCodeAt(0));
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setSize(window.innerWidth, window.innerHeight);
document.body.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0xdfe6ee);
scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8070, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.8);
sun.position.set(0.5, 1.0, 0.3);
scene.add(sun);

const camera = new THREE.PerspectiveCamera(45, window.innerWidth / window.innerHeight, 1, 1e6);
const controls = new OrbitControls(camera, renderer.domElement);

function render() {
  renderer.render(scene, camera);
}

new GLTFLoader().parse(bytes.buffer, "", (gltf) => {
  gltf.scene.traverse((node) => {
    if (node.isMesh) {
      // vertex colours, flat-shaded: the file carries no normals
      node.material = new THREE.MeshLambertMaterial({ vertexColors: true, flatShading: true, side: THREE.DoubleSide });
    }
  });
  scene.add(gltf.scene);
  const box = new THREE.Box3().setFromObject(gltf.scene);
  const size = box.getSize(new THREE.Vector3());
  const centre = box.getCenter(new THREE.Vector3());
  const span = Math.max(size.x, size.z);
  camera.position.set(centre.x - 0.3 * span, centre.y + 1.0 * span, centre.z + 1.1 * span);
  camera.near = span / 1000;
  camera.far = 20 * span;
  camera.updateProjectionMatrix();
  controls.target.copy(centre);
  controls.update();
  render();
  document.body.dataset.ready = "true";
  const extras = gltf.scenes && gltf.scenes[0] && gltf.scenes[0].userData;
  if (extras && extras.crs) {
    document.getElementById("info").textContent += ` | ${extras.crs}, origin ${extras.origin.map((v) => v.toFixed(1)).join(", ")}`;
  }
}, (error) => {
  document.body.dataset.ready = "error";
  document.getElementById("info").textContent = "could not read the scene: " + error;
});

controls.addEventListener("change", render);
window.addEventListener("resize", () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  render();
});
