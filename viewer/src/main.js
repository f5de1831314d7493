// Strata map viewer: opens the bundle's map.glb (strata.scene v1, see formats/gltf/README.md),
// one checkbox per layer node, a label at each marker. three.js is bundled into viewer.js at
// build time (build.mjs); the page fetches nothing but its own files and the .glb.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { CSS2DRenderer, CSS2DObject } from 'three/addons/renderers/CSS2DRenderer.js';

// Layer nodes in the order the panel lists them, with their panel names and swatches (sRGB).
const LAYERS = [
  { node: 'grid', title: 'Occupancy grid', swatch: '#cdcdcd', visible: true },
  { node: 'cloud_rgb', title: 'Point cloud', swatch: '#a08060', visible: true },
  { node: 'cloud_labels', title: 'Ground / obstacle', swatch: '#33cc33', visible: false },
  { node: 'markers', title: 'Markers', swatch: '#ff00c8', visible: true },
  { node: 'labels', title: 'Marker names', swatch: '#ffffff', visible: true },
  { node: 'trajectory', title: 'Trajectory', swatch: '#1565ff', visible: true },
  { node: 'loop_closures', title: 'Loop closures', swatch: '#ffd400', visible: true },
  { node: 'path', title: 'Path', swatch: '#00e5ff', visible: true },
  { node: 'changes', title: 'Changes between sessions', swatch: '#ff8c00', visible: true },
];
const POINT_SIZE_PX = 2;

const view = document.getElementById('view');
const status = document.getElementById('status');
const layersBox = document.getElementById('layers');

const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setSize(view.clientWidth, view.clientHeight);
renderer.setClearColor(0x10131a, 1);
view.appendChild(renderer.domElement);
const labelRenderer = new CSS2DRenderer();
labelRenderer.setSize(view.clientWidth, view.clientHeight);
labelRenderer.domElement.style.position = 'absolute';
labelRenderer.domElement.style.top = '0';
labelRenderer.domElement.style.pointerEvents = 'none';
view.appendChild(labelRenderer.domElement);

const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(45, view.clientWidth / view.clientHeight, 0.05, 5000);
const controls = new OrbitControls(camera, renderer.domElement);
const layerObjects = new Map();  // layer name -> Object3D (labels: a Group of CSS2DObjects)
const markerInfo = [];           // {name, position_m, object, element (its label)}

// Centres the picture in the part of the page right of the panel.
function fitView() {
  const w = view.clientWidth, h = view.clientHeight;
  const panel = document.getElementById('panel');
  const shift = Math.min(panel.offsetLeft + panel.offsetWidth, w / 3);
  camera.aspect = w / h;
  camera.setViewOffset(w, h, -shift / 2, 0, w, h);
  camera.updateProjectionMatrix();
}

function render() {
  renderer.render(scene, camera);
  labelRenderer.render(scene, camera);
}
controls.addEventListener('change', render);
window.addEventListener('resize', () => {
  fitView();
  renderer.setSize(view.clientWidth, view.clientHeight);
  labelRenderer.setSize(view.clientWidth, view.clientHeight);
  render();
});

function setLayer(name, visible) {
  const object = layerObjects.get(name);
  if (!object) return false;
  object.visible = visible;
  if (name === 'labels') {
    // CSS2DRenderer hides labels of invisible objects only on the next render; do it now too.
    object.traverse((o) => { if (o.isCSS2DObject) o.element.style.display = visible ? '' : 'none'; });
  }
  const box = document.getElementById(`layer-${name}`);
  if (box) box.checked = visible;
  render();
  return true;
}

function addToggle(layer) {
  const label = document.createElement('label');
  const box = document.createElement('input');
  box.type = 'checkbox';
  box.id = `layer-${layer.node}`;
  box.checked = layer.visible;
  box.addEventListener('change', () => setLayer(layer.node, box.checked));
  const swatch = document.createElement('span');
  swatch.className = 'swatch';
  swatch.style.background = layer.swatch;
  label.append(box, swatch, layer.title);
  layersBox.appendChild(label);
}

// Frames the whole map from above and a little to the south (map -y), north up on screen.
function frame(root) {
  const box = new THREE.Box3().setFromObject(root);
  const centre = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3());
  const radius = Math.max(size.x, size.z, 1) * 0.5;
  const distance = radius / Math.tan(THREE.MathUtils.degToRad(camera.fov / 2)) * 1.15;
  camera.position.set(centre.x, centre.y + distance * 0.94, centre.z + distance * 0.34);
  camera.near = distance / 100;
  camera.far = distance * 10;
  fitView();
  controls.target.copy(centre);
  controls.update();
}

function onLoad(gltf) {
  const root = gltf.scene;
  scene.add(root);
  const extras = gltf.asset?.extras ?? {};
  if (extras.format !== 'strata.scene') {
    throw new Error(`not a Strata scene (asset.extras.format = ${extras.format})`);
  }
  for (const layer of LAYERS) {
    if (layer.node === 'labels') continue;
    const object = root.getObjectByName(layer.node);
    if (object) layerObjects.set(layer.node, object);
  }
  root.traverse((o) => {
    if (o.isPoints) o.material.size = POINT_SIZE_PX;
  });
  // Change regions lie flat on the floor: drawn over the cloud's floor points, under markers.
  layerObjects.get('changes')?.traverse((o) => {
    if (o.isMesh) {
      o.material.depthTest = false;
      o.renderOrder = 5;
    }
  });
  const markers = layerObjects.get('markers');
  if (markers) {
    // Markers are drawn over everything: one placed inside an obstacle's points stays visible.
    markers.traverse((o) => {
      if (o.isMesh) {
        o.material.depthTest = false;
        o.renderOrder = 10;
      }
    });
    const labels = new THREE.Group();
    labels.name = 'labels';
    markers.updateMatrixWorld(true);
    for (const node of markers.children) {
      const name = node.userData.name ?? node.name;
      const div = document.createElement('div');
      div.className = 'marker-label';
      div.textContent = name;
      div.dataset.name = name;
      const label = new CSS2DObject(div);
      const box = new THREE.Box3().setFromObject(node);
      label.position.set(node.position.x, box.max.y, node.position.z);
      label.center.set(0.5, 1.3);  // the label sits just above the marker
      labels.add(label);
      markerInfo.push({ name, position_m: node.userData.position_m, object: node, element: div });
    }
    scene.add(labels);
    layerObjects.set('labels', labels);
  }
  for (const layer of LAYERS) {
    if (!layerObjects.has(layer.node)) continue;
    addToggle(layer);
    layerObjects.get(layer.node).visible = layer.visible;
  }
  frame(root);
  render();
  const cloud = root.getObjectByName('cloud_rgb');
  status.textContent = `${layerObjects.size} layers, ${markerInfo.length} markers` +
    (cloud ? `, ${cloud.userData.points_in_scene} of ${cloud.userData.points_total} points` : '');
  document.body.dataset.ready = '1';
}

// Test and scripting hooks.
window.strataViewer = {
  setLayer,
  layers: () => [...layerObjects.keys()],
  // Each marker's name, its label's page position and its centre projected to the page.
  markers: () => {
    const rect = renderer.domElement.getBoundingClientRect();
    return markerInfo.map((m) => {
      const p = m.object.getWorldPosition(new THREE.Vector3()).project(camera);
      const el = m.element;
      const r = el.getBoundingClientRect();
      return {
        name: m.name,
        position_m: m.position_m,
        screen: [rect.left + (p.x + 1) / 2 * rect.width, rect.top + (1 - p.y) / 2 * rect.height],
        label: { x: r.left + r.width / 2, y: r.top + r.height / 2, visible: el.style.display !== 'none' && r.width > 0 },
      };
    });
  },
};

const glb = new URLSearchParams(window.location.search).get('glb') ?? 'map.glb';
new GLTFLoader().load(glb, (gltf) => {
  try {
    onLoad(gltf);
  } catch (error) {
    fail(error);
  }
}, undefined, fail);

function fail(error) {
  status.textContent = `Cannot open ${glb}: ${error.message ?? error}`;
  status.className = 'error';
  document.body.dataset.error = String(error.message ?? error);
}
