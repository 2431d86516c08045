// penumbra's walkthrough viewer (paper §5.2: Gouraud-shaded interpolants, walked through
// interactively). It draws a `penumbra bake` glTF: vertex colours are outgoing radiance / the
// bake's radiance_scale, so exposure * radiance_scale, then a clamp and the sRGB curve
// (three's LinearToneMapping + sRGB output) give the pixels `penumbra render -o X.png` writes.
// The first frame is the scene's first camera; orbit and walk controls; cameras selectable.
// `#noui` in the URL hides the panel (screenshots).
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

function decodeBase64(text) {
  const bin = atob(text.trim());
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
  return bytes.buffer;
}

function panel(cameras, onCamera, onMode) {
  const div = document.createElement('div');
  div.style.cssText = 'position:absolute;top:8px;left:8px;padding:6px 8px;background:rgba(0,0,0,.6);color:#ddd;' +
    'font:12px sans-serif;border-radius:4px;user-select:none';
  const select = document.createElement('select');
  cameras.forEach((c, i) => select.add(new Option(c.name.replace(/^camera:/, ''), String(i))));
  select.onchange = () => onCamera(Number(select.value));
  const mode = document.createElement('button');
  mode.textContent = 'walk';
  mode.onclick = () => { mode.textContent = onMode() === 'walk' ? 'orbit' : 'walk'; };
  const help = document.createElement('div');
  help.textContent = 'orbit: drag, wheel, right-drag · walk: W A S D, Q E down/up, drag to look, Shift faster';
  help.style.marginTop = '4px';
  div.append('camera ', select, ' ', mode, help);
  document.body.appendChild(div);
}

export function start(base64Glb) {
  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setSize(window.innerWidth, window.innerHeight);
  renderer.outputColorSpace = THREE.SRGBColorSpace;
  renderer.toneMapping = THREE.LinearToneMapping;
  document.body.appendChild(renderer.domElement);

  new GLTFLoader().parse(decodeBase64(base64Glb), '', (gltf) => {
    const scene = gltf.scene;
    scene.background = new THREE.Color(0, 0, 0);
    scene.updateMatrixWorld(true);
    const info = scene.userData.penumbra ?? {};
    renderer.toneMappingExposure = (info.exposure ?? 1) * (info.radiance_scale ?? 1);
    const box = new THREE.Box3().setFromObject(scene);
    const extent = box.getSize(new THREE.Vector3()).length() || 1;

    const view = new THREE.PerspectiveCamera(50, window.innerWidth / window.innerHeight, extent * 1e-3, extent * 10);
    const controls = new OrbitControls(view, renderer.domElement);
    let mode = 'orbit';
    const keys = new Set();
    const euler = new THREE.Euler(0, 0, 0, 'YXZ');

    function useCamera(i) {
      const cam = gltf.cameras[i];
      if (!cam) return;
      cam.getWorldPosition(view.position);
      cam.getWorldQuaternion(view.quaternion);
      view.fov = cam.fov;
      view.updateProjectionMatrix();
      const t = cam.userData.target;
      const target = t ? new THREE.Vector3(...t).applyMatrix4(cam.parent.matrixWorld)
        : view.position.clone().add(new THREE.Vector3(0, 0, -1).applyQuaternion(view.quaternion));
      controls.target.copy(target);
      view.lookAt(target);
      controls.update();
      euler.setFromQuaternion(view.quaternion);
    }
    function toggleMode() {
      mode = mode === 'orbit' ? 'walk' : 'orbit';
      controls.enabled = mode === 'orbit';
      if (mode === 'walk') euler.setFromQuaternion(view.quaternion);
      else {
        const d = Math.max(view.position.distanceTo(controls.target), extent * 0.05);
        controls.target.copy(view.position).add(new THREE.Vector3(0, 0, -d).applyQuaternion(view.quaternion));
        controls.update();
      }
      return mode;
    }
    useCamera(0);
    if (!location.hash.includes('noui')) panel(gltf.cameras, useCamera, toggleMode);

    window.addEventListener('keydown', (e) => keys.add(e.key.toLowerCase()));
    window.addEventListener('keyup', (e) => keys.delete(e.key.toLowerCase()));
    let drag = null;
    renderer.domElement.addEventListener('pointerdown', (e) => { if (mode === 'walk') drag = [e.clientX, e.clientY]; });
    window.addEventListener('pointerup', () => { drag = null; });
    window.addEventListener('pointermove', (e) => {
      if (!drag || mode !== 'walk') return;
      euler.y -= (e.clientX - drag[0]) * 0.004;
      euler.x = Math.max(-1.5, Math.min(1.5, euler.x - (e.clientY - drag[1]) * 0.004));
      drag = [e.clientX, e.clientY];
      view.quaternion.setFromEuler(euler);
    });
    window.addEventListener('resize', () => {
      view.aspect = window.innerWidth / window.innerHeight;
      view.updateProjectionMatrix();
      renderer.setSize(window.innerWidth, window.innerHeight);
    });

    const clock = new THREE.Clock();
    let frames = 0;
    renderer.setAnimationLoop(() => {
      const dt = Math.min(clock.getDelta(), 0.1);
      if (mode === 'walk' && keys.size) {
        const speed = extent * 0.15 * dt * (keys.has('shift') ? 4 : 1);
        const fwd = new THREE.Vector3(0, 0, -1).applyQuaternion(view.quaternion);
        fwd.y = 0;
        fwd.normalize();
        const right = new THREE.Vector3().crossVectors(fwd, new THREE.Vector3(0, 1, 0));
        if (keys.has('w')) view.position.addScaledVector(fwd, speed);
        if (keys.has('s')) view.position.addScaledVector(fwd, -speed);
        if (keys.has('d')) view.position.addScaledVector(right, speed);
        if (keys.has('a')) view.position.addScaledVector(right, -speed);
        if (keys.has('e')) view.position.y += speed;
        if (keys.has('q')) view.position.y -= speed;
      }
      renderer.render(scene, view);
      if (++frames === 2) window.penumbraReady = true;
    });
  }, (err) => {
    document.body.textContent = 'penumbra viewer: cannot read the embedded glTF: ' + err;
    window.penumbraError = String(err);
  });
}
