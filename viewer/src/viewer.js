// penumbra's walkthrough viewer (paper §5.2: Gouraud-shaded interpolants, walked through
// interactively). It draws a `penumbra bake` glTF: vertex colours are outgoing radiance / the
// bake's radiance_scale, so exposure * radiance_scale, then a clamp and the sRGB curve give the
// pixels `penumbra render -o X.png` writes.
// Pixels are area means, as `render`'s (its default: 64 samples per pixel, box filter): the
// scene is drawn into a linear half-float target k x k times the canvas (k = 8, less where that
// would exceed 16 M samples), then each pixel is the mean of its k x k samples, exposed, clamped
// and sRGB-encoded — the same order as render -o X.png (mean radiance, then the curve).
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

// k x k samples per pixel within a budget of samples and the GPU's largest target.
function supersampling(renderer, w, h) {
  const max = renderer.capabilities.maxTextureSize;
  let k = Math.floor(Math.sqrt((16 << 20) / Math.max(1, w * h)));
  k = Math.max(1, Math.min(8, k, Math.floor(max / Math.max(w, h))));
  return k;
}

// The box filter and the output curve: mean of the k x k linear samples of each pixel, times the
// exposure, clamped, then sRGB (IEC 61966-2-1, as io/image.cpp's PNG writer).
function resolvePass(target) {
  const material = new THREE.ShaderMaterial({
    glslVersion: THREE.GLSL3,
    uniforms: { samples: { value: target.texture }, k: { value: 1 }, exposure: { value: 1 } },
    vertexShader: 'void main() { gl_Position = vec4(position.xy, 0.0, 1.0); }',
    fragmentShader: `
      uniform sampler2D samples;
      uniform int k;
      uniform float exposure;
      out highp vec4 colour;
      void main() {
        ivec2 base = ivec2(gl_FragCoord.xy) * k;
        vec3 sum = vec3(0.0);
        for (int y = 0; y < k; ++y)
          for (int x = 0; x < k; ++x) sum += texelFetch(samples, base + ivec2(x, y), 0).rgb;
        vec3 c = clamp(sum / float(k * k) * exposure, 0.0, 1.0);
        colour = vec4(mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c)), 1.0);
      }`,
    depthTest: false,
    depthWrite: false,
  });
  const scene = new THREE.Scene();
  const quad = new THREE.Mesh(new THREE.PlaneGeometry(2, 2), material);
  quad.frustumCulled = false;
  scene.add(quad);
  return { scene, camera: new THREE.Camera(), material };
}

export function start(base64Glb) {
  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setSize(window.innerWidth, window.innerHeight);
  // A shader that does not compile draws nothing: say so (the screenshot test reads it).
  renderer.debug.onShaderError = (gl, program, vs, fs) => {
    window.penumbraError = 'shader error: ' + (gl.getShaderInfoLog(fs) || gl.getShaderInfoLog(vs) || gl.getProgramInfoLog(program));
  };
  document.body.appendChild(renderer.domElement);
  // Linear radiance: no tone mapping or colour-space change until the resolve pass.
  const target = new THREE.WebGLRenderTarget(1, 1, { type: THREE.HalfFloatType, depthBuffer: true });
  target.texture.minFilter = target.texture.magFilter = THREE.NearestFilter;
  const resolve = resolvePass(target);
  function fitTarget() {
    const w = window.innerWidth, h = window.innerHeight, k = supersampling(renderer, w, h);
    target.setSize(w * k, h * k);
    resolve.material.uniforms.k.value = k;
  }
  fitTarget();

  new GLTFLoader().parse(decodeBase64(base64Glb), '', (gltf) => {
    const scene = gltf.scene;
    scene.background = new THREE.Color(0, 0, 0);
    scene.updateMatrixWorld(true);
    const info = scene.userData.penumbra ?? {};
    resolve.material.uniforms.exposure.value = (info.exposure ?? 1) * (info.radiance_scale ?? 1);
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
      fitTarget();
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
      renderer.setRenderTarget(target);
      renderer.render(scene, view);
      renderer.setRenderTarget(null);
      renderer.render(resolve.scene, resolve.camera);
      if (++frames === 2) window.penumbraReady = true;
    });
  }, (err) => {
    document.body.textContent = 'penumbra viewer: cannot read the embedded glTF: ' + err;
    window.penumbraError = String(err);
  });
}
