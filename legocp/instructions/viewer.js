/* legocp booklet: the interactive 3D viewer (three.js, inlined before this script).
 * Reads the layout from <script id="lcp-data" type="application/json">: bricks in
 * building order as flat [x, y, z, w, d, ...], a colour index per brick into "pal",
 * "ends" (the end of each step in that order) and "parts" (LDraw part by "SxL"). */
(function () {
  'use strict';
  const D = JSON.parse(document.getElementById('lcp-data').textContent);
  const canvas = document.getElementById('lcp-canvas');
  const info = document.getElementById('lcp-info');
  const slider = document.getElementById('lcp-slider');
  const label = document.getElementById('lcp-label');
  const above = document.getElementById('lcp-above');
  const follow = document.getElementById('lcp-follow');
  const B = D.b, n = B.length / 5, N = D.ends.length, H = 1.2, GAP = 0.04;
  const api = { ready: false, step: N, n: n, steps: N, data: D };
  window.lcpViewer = api;
  if (typeof THREE === 'undefined') { info.textContent = 'The 3D viewer could not load.'; return; }
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ canvas: canvas, antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    info.textContent = 'This browser cannot draw WebGL, so there is no 3D view: ' + e.message;
    return;
  }
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf3f4f6);
  const camera = new THREE.PerspectiveCamera(30, 1, 0.1, 20000);
  camera.up.set(0, 0, 1);
  const hemi = new THREE.HemisphereLight(0xffffff, 0x8a8a96, 2.2);
  hemi.position.set(0, 0, 1);
  scene.add(hemi);
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(-0.45, -0.75, 1.0);
  scene.add(sun);

  const startOf = (s) => (s <= 1 ? 0 : D.ends[s - 2]);
  const stepOf = new Int32Array(n);
  for (let s = 1, i = 0; s <= N; s++) for (; i < D.ends[s - 1]; i++) stepOf[i] = s;
  const pal = D.pal.map((p) => new THREE.Color(p[0]));
  const white = new THREE.Color(0xffffff);

  // one instanced box per brick, in building order: count = the bricks built so far
  const box = new THREE.BoxGeometry(1, 1, 1).translate(0.5, 0.5, 0.5);
  const mesh = new THREE.InstancedMesh(box, new THREE.MeshLambertMaterial(), n);
  const ghost = new THREE.InstancedMesh(box, new THREE.MeshBasicMaterial({
    color: 0x7d8fa3, transparent: true, opacity: 0.13, depthWrite: false }), n);
  const m = new THREE.Matrix4();
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  function place(i, target, slot) {
    const x = B[5 * i], y = B[5 * i + 1], z = B[5 * i + 2], w = B[5 * i + 3], d = B[5 * i + 4];
    m.makeScale(w - GAP, d - GAP, H - GAP);
    m.setPosition(x + GAP / 2, y + GAP / 2, z * H);
    target.setMatrixAt(slot, m);
  }
  for (let i = 0; i < n; i++) {
    place(i, mesh, i);
    place(i, ghost, n - 1 - i);  // reversed: the later bricks are the first "count"
    const x = B[5 * i], y = B[5 * i + 1], z = B[5 * i + 2];
    lo[0] = Math.min(lo[0], x); lo[1] = Math.min(lo[1], y); lo[2] = Math.min(lo[2], z * H);
    hi[0] = Math.max(hi[0], x + B[5 * i + 3]); hi[1] = Math.max(hi[1], y + B[5 * i + 4]);
    hi[2] = Math.max(hi[2], (z + 1) * H);
  }
  for (let i = 0; i < n; i++) mesh.setColorAt(i, pal[D.c[i]]);
  mesh.frustumCulled = false;
  ghost.frustumCulled = false;
  scene.add(mesh);
  scene.add(ghost);

  // studs: on every brick up to STUDS cells, else only on the step's bricks
  const cyl = new THREE.CylinderGeometry(0.3, 0.3, 0.18, 12).rotateX(Math.PI / 2)
    .translate(0.5, 0.5, 0.09);
  let cells = 0;
  for (let i = 0; i < n; i++) cells += B[5 * i + 3] * B[5 * i + 4];
  const allStuds = cells <= 15000;
  const studOwner = [];
  const studs = new THREE.InstancedMesh(cyl, new THREE.MeshLambertMaterial(),
    allStuds ? cells : 400);
  function studsOf(i, slot, colour) {
    const x = B[5 * i], y = B[5 * i + 1], z = B[5 * i + 2], w = B[5 * i + 3], d = B[5 * i + 4];
    for (let a = 0; a < w; a++) for (let b = 0; b < d; b++) {
      if (slot >= studs.instanceMatrix.count) return slot;
      m.makeTranslation(x + a, y + b, (z + 1) * H - GAP);
      studs.setMatrixAt(slot, m);
      studs.setColorAt(slot, colour);
      studOwner[slot] = i;
      slot++;
    }
    return slot;
  }
  const studEnd = new Int32Array(n);
  if (allStuds) {
    let slot = 0;
    for (let i = 0; i < n; i++) { slot = studsOf(i, slot, pal[D.c[i]]); studEnd[i] = slot; }
  }
  studs.frustumCulled = false;
  scene.add(studs);

  // outlines of the step's bricks (and of the picked one)
  const edges = new THREE.LineSegments(new THREE.BufferGeometry(),
    new THREE.LineBasicMaterial({ color: 0x000000 }));
  const picked = new THREE.LineSegments(new THREE.BufferGeometry(),
    new THREE.LineBasicMaterial({ color: 0xff00cc }));
  scene.add(edges);
  scene.add(picked);
  function boxLines(list, pad) {
    const p = [];
    for (const i of list) {
      const x0 = B[5 * i] - pad, y0 = B[5 * i + 1] - pad, z0 = B[5 * i + 2] * H - pad;
      const x1 = B[5 * i] + B[5 * i + 3] + pad, y1 = B[5 * i + 1] + B[5 * i + 4] + pad;
      const z1 = (B[5 * i + 2] + 1) * H + pad;
      const c = [[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                 [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]];
      for (const [a, b] of [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4],
                            [0, 4], [1, 5], [2, 6], [3, 7]]) p.push(...c[a], ...c[b]);
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(p, 3));
    return g;
  }

  const controls = new THREE.OrbitControls(camera, canvas);
  controls.enableDamping = false;
  controls.addEventListener('change', draw);
  let view = new THREE.Vector3(-0.55, -0.95, 0.75).normalize();  // from front left, above

  function frame(l, h, keepDirection) {
    const centre = new THREE.Vector3((l[0] + h[0]) / 2, (l[1] + h[1]) / 2, (l[2] + h[2]) / 2);
    const size = Math.max(h[0] - l[0], h[1] - l[1], h[2] - l[2], 12);
    const cur = camera.position.clone().sub(controls.target);
    if (keepDirection && cur.lengthSq() > 1e-9) view = cur.normalize();
    const dist = 0.62 * size / Math.tan((camera.fov * Math.PI) / 360) + size * 0.3;
    controls.target.copy(centre);
    camera.position.copy(centre).addScaledVector(view, dist);
    camera.near = dist / 100; camera.far = dist * 20 + 2000;
    camera.updateProjectionMatrix();
    controls.update();
  }

  function showStep(s, opts) {
    s = Math.max(1, Math.min(N, s | 0));
    api.step = s;
    const a = startOf(s), e = D.ends[s - 1];
    const fade = new THREE.Color();
    for (let i = 0; i < e; i++) {
      const c = pal[D.c[i]];
      if (i < a && s < N) fade.copy(c).lerp(white, 0.6); else fade.copy(c);
      mesh.setColorAt(i, fade);
    }
    mesh.count = e;
    mesh.instanceColor.needsUpdate = true;
    mesh.computeBoundingSphere();
    ghost.count = above.checked ? n - e : 0;
    if (allStuds) {
      for (let k = 0; k < studEnd[e - 1]; k++) {
        const i = studOwner[k];
        const c = pal[D.c[i]];
        if (i < a && s < N) fade.copy(c).lerp(white, 0.6); else fade.copy(c);
        studs.setColorAt(k, fade);
      }
      studs.count = studEnd[e - 1];
    } else {
      let slot = 0;
      for (let i = a; i < e; i++) slot = studsOf(i, slot, pal[D.c[i]]);
      studs.count = slot;
    }
    studs.instanceMatrix.needsUpdate = true;
    if (studs.instanceColor) studs.instanceColor.needsUpdate = true;
    studs.computeBoundingSphere();
    const list = [];
    for (let i = a; i < e; i++) list.push(i);
    edges.geometry.dispose();
    edges.geometry = s < N ? boxLines(list, 0.01) : new THREE.BufferGeometry();
    picked.geometry.dispose();
    picked.geometry = new THREE.BufferGeometry();
    if (follow.checked && !(opts && opts.noFrame)) {
      if (s < N) {
        const l = [Infinity, Infinity, Infinity], h = [-Infinity, -Infinity, -Infinity];
        for (const i of list) {
          l[0] = Math.min(l[0], B[5 * i]); l[1] = Math.min(l[1], B[5 * i + 1]);
          h[0] = Math.max(h[0], B[5 * i] + B[5 * i + 3]); h[1] = Math.max(h[1], B[5 * i + 1] + B[5 * i + 4]);
          l[2] = Math.min(l[2], Math.max(0, B[5 * i + 2] - 2) * H); h[2] = Math.max(h[2], (B[5 * i + 2] + 1) * H);
        }
        frame(l, h, true);
      } else frame(lo, hi, true);
    }
    slider.value = String(s);
    const layer = D.layers[s - 1];
    label.textContent = 'Step ' + s + ' of ' + N + ' (layer ' + layer + ', ' + (e - a) +
      ' brick' + (e - a === 1 ? '' : 's') + ')';
    canvas.dataset.step = String(s);
    draw();
  }

  let quiet = false;  // no drawing while a snapshot puts the scene back
  function draw() { if (!quiet) renderer.render(scene, camera); }

  function resize() {
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (!w || !h) return;
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    draw();
  }
  new ResizeObserver(resize).observe(canvas);

  // click (not drag) a brick: its part, colour and position
  const ray = new THREE.Raycaster();
  let down = null;
  canvas.addEventListener('pointerdown', (ev) => { down = [ev.clientX, ev.clientY]; });
  canvas.addEventListener('pointerup', (ev) => {
    if (!down || Math.hypot(ev.clientX - down[0], ev.clientY - down[1]) > 4) return;
    pick(ev.clientX, ev.clientY);
  });
  function pick(cx, cy) {
    const r = canvas.getBoundingClientRect();
    const p = new THREE.Vector2(((cx - r.left) / r.width) * 2 - 1, -((cy - r.top) / r.height) * 2 + 1);
    ray.setFromCamera(p, camera);
    const hit = ray.intersectObject(mesh, false)[0];
    if (!hit) { info.textContent = 'No brick there.'; return null; }
    const i = hit.instanceId;
    const x = B[5 * i], y = B[5 * i + 1], z = B[5 * i + 2], w = B[5 * i + 3], d = B[5 * i + 4];
    const key = Math.min(w, d) + 'x' + Math.max(w, d);
    const col = D.pal[D.c[i]];
    info.innerHTML = '';
    const sw = document.createElement('span');
    sw.className = 'sw';
    sw.style.background = col[0];
    info.appendChild(sw);
    info.appendChild(document.createTextNode(
      'Brick ' + key.replace('x', ' x ') + ' (part ' + D.parts[key] + '), ' + col[1] +
      ' (LDraw ' + col[2] + '), studs x ' + x + '-' + (x + w - 1) + ', y ' + y + '-' +
      (y + d - 1) + ', layer ' + z + ', step ' + stepOf[i]));
    info.dataset.part = D.parts[key];
    picked.geometry.dispose();
    picked.geometry = boxLines([i], 0.05);
    draw();
    return i;
  }

  slider.max = String(N);
  slider.addEventListener('input', () => showStep(+slider.value));
  document.getElementById('lcp-prev').addEventListener('click', () => showStep(api.step - 1));
  document.getElementById('lcp-next').addEventListener('click', () => showStep(api.step + 1));
  above.addEventListener('change', () => showStep(api.step, { noFrame: true }));
  follow.addEventListener('change', () => showStep(api.step));
  document.addEventListener('keydown', (ev) => {
    if (ev.target && ev.target.tagName === 'INPUT' && ev.target.type !== 'checkbox') return;
    if (ev.key === 'ArrowRight' || ev.key === 'PageDown') showStep(api.step + 1);
    if (ev.key === 'ArrowLeft' || ev.key === 'PageUp') showStep(api.step - 1);
  });
  for (const b of document.querySelectorAll('button.in3d')) {
    b.addEventListener('click', () => {
      showStep(+b.dataset.step);
      document.getElementById('lcp-viewer').scrollIntoView({ block: 'nearest' });
    });
  }

  api.showStep = showStep;
  api.pick = pick;
  // where brick i's top centre is on the screen (for tests and tours)
  api.screenOf = function (i) {
    const v = new THREE.Vector3(B[5 * i] + B[5 * i + 3] / 2, B[5 * i + 1] + B[5 * i + 4] / 2,
      (B[5 * i + 2] + 1) * H).project(camera);
    const r = canvas.getBoundingClientRect();
    return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
  };
  resize();
  // a 3D picture of each step framed on it, made when its section scrolls into view
  // (and for print, every missing one when there are at most SHOTS steps: each takes
  // 0.1-1 s in a software renderer)
  const SHOTS = 60;
  function snapshot(s, img) {
    const keep = { step: api.step, pos: camera.position.clone(), target: controls.target.clone() };
    const f = follow.checked, g = above.checked;
    renderer.setSize(480, 330, false);
    camera.aspect = 480 / 330;
    camera.updateProjectionMatrix();
    follow.checked = true;
    above.checked = false;
    showStep(s);
    img.src = canvas.toDataURL('image/png');
    follow.checked = f;
    above.checked = g;
    quiet = true;
    showStep(keep.step, { noFrame: true });
    camera.position.copy(keep.pos);
    controls.target.copy(keep.target);
    controls.update();
    quiet = false;
    resize();
  }
  const queue = [];
  let pending = false;
  function work() {
    pending = false;
    const img = queue.shift();
    if (!img) return;
    if (!img.getAttribute('src')) snapshot(+img.dataset.step, img);
    if (queue.length) { pending = true; setTimeout(work, 60); }
  }
  const shots = new IntersectionObserver((entries) => {
    for (const en of entries) {
      if (!en.isIntersecting) continue;
      const img = en.target.querySelector('img.shot');
      if (img && !img.getAttribute('src')) queue.push(img);
    }
    if (queue.length && !pending) { pending = true; setTimeout(work, 60); }
  }, { rootMargin: '100px 0px' });
  // on a wide screen the viewer stays beside the steps and follows the scrolling
  const wide = window.matchMedia('(min-width: 1500px)');
  const middle = new IntersectionObserver((entries) => {
    if (!wide.matches) return;
    for (const en of entries) if (en.isIntersecting) showStep(+en.target.dataset.step);
  }, { rootMargin: '-45% 0px -45% 0px' });
  for (const sec of document.querySelectorAll('section.step')) {
    shots.observe(sec);
    middle.observe(sec);
  }
  window.addEventListener('beforeprint', () => {
    if (N > SHOTS) return;
    for (const img of document.querySelectorAll('img.shot')) {
      if (!img.getAttribute('src')) snapshot(+img.dataset.step, img);
    }
  });
  api.snapshot = snapshot;

  showStep(N);
  api.ready = true;
})();
