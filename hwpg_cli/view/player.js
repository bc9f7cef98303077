// hwpg view: the player around meshcat's viewer (play/pause, time slider, speed,
// camera that follows the robot, the support polygon of the current phase).
// Reads the scene (meshcat commands, base64 msgpack, one per line) and the
// plan's timing from the page; exposes window.hwpgView for tests and scripts.
(function () {
  "use strict";
  const info = JSON.parse(document.getElementById("hwpg-info").textContent);
  const viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  const THREE = MeshCat.THREE;

  function bytes(b64) {
    const s = atob(b64);
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  for (const line of document.getElementById("hwpg-scene").textContent.split("\n")) {
    if (line.trim()) viewer.handle_command_bytearray(bytes(line.trim()));
  }
  const animator = viewer.animator;

  // -- the current support polygon: one fill and one outline, updated each frame
  const maxVertices = 16;
  const fillGeometry = new THREE.BufferGeometry();
  fillGeometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(3 * 3 * maxVertices), 3));
  const fill = new THREE.Mesh(fillGeometry, new THREE.MeshBasicMaterial(
    {color: 0xffd700, transparent: true, opacity: 0.45, side: THREE.DoubleSide, depthWrite: false}));
  const outlineGeometry = new THREE.BufferGeometry();
  outlineGeometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(3 * maxVertices), 3));
  const outline = new THREE.LineLoop(outlineGeometry, new THREE.LineBasicMaterial({color: 0xb8860b}));
  fill.name = "support_polygon"; outline.name = "support_outline";
  viewer.scene.add(fill); viewer.scene.add(outline);
  let phase = -1;

  function showPhase(t) {
    const phases = info.support;
    let k = phase >= 0 && phase < phases.length && phases[phase][0] <= t && t <= phases[phase][1] ? phase : -1;
    if (k < 0) k = phases.findIndex(p => p[0] <= t && t <= p[1] + info.dt);
    if (k === phase) return;
    phase = k;
    const z = 0.003;
    if (k < 0) { fill.visible = outline.visible = false; return; }
    const poly = phases[k][2].slice(0, maxVertices);
    const line = outlineGeometry.attributes.position, tri = fillGeometry.attributes.position;
    poly.forEach((p, i) => line.setXYZ(i, p[0], p[1], z));
    for (let i = 1; i + 1 < poly.length; i++) {  // a fan: the polygon is convex
      tri.setXYZ(3 * (i - 1), poly[0][0], poly[0][1], z);
      tri.setXYZ(3 * (i - 1) + 1, poly[i][0], poly[i][1], z);
      tri.setXYZ(3 * (i - 1) + 2, poly[i + 1][0], poly[i + 1][1], z);
    }
    outlineGeometry.setDrawRange(0, poly.length); line.needsUpdate = true;
    fillGeometry.setDrawRange(0, 3 * Math.max(0, poly.length - 2)); tri.needsUpdate = true;
    fill.visible = outline.visible = true;
  }

  // -- camera: beside the start of the walk, then following the waist
  const camera = viewer.camera, controls = viewer.controls;
  // meshcat's camera hangs under a node turned +90 deg about x (three.js is y-up, the scene z-up)
  function local(v) { return new THREE.Vector3(v[0], v[2], -v[1]); }
  function focus(k) { const f = info.focus[k]; return [f[0], f[1], info.focusHeight]; }
  const start = focus(0);
  let lastFocus = start;
  function resetCamera() {  // beside the robot's start, looking at its waist from its right front
    camera.position.copy(local([start[0] + 0.9, start[1] - 2.6, start[2] + 0.6]));
    controls.target.copy(local(start));
    controls.update();
    lastFocus = start;
    viewer.set_dirty();
  }
  resetCamera();

  const ui = {
    button: document.getElementById("hwpg-play"), slider: document.getElementById("hwpg-time"),
    label: document.getElementById("hwpg-label"), speed: document.getElementById("hwpg-speed"),
    follow: document.getElementById("hwpg-follow"),
  };
  ui.slider.max = animator.duration.toFixed(3);
  ui.speed.value = "1";
  ui.button.addEventListener("click", () => (animator.playing ? animator.pause() : animator.play()));
  ui.slider.addEventListener("input", () => { animator.seek(parseFloat(ui.slider.value)); });
  ui.speed.addEventListener("change", () => { animator.mixer.timeScale = parseFloat(ui.speed.value); });

  function animationTime() {
    return animator.actions.length ? animator.actions[0].time : 0;
  }
  function tick() {
    const tau = animationTime();
    const k = Math.max(0, Math.min(info.focus.length - 1, Math.round(tau * info.fps)));
    showPhase(info.t0 + tau);
    if (ui.follow.checked) {
      const f = focus(k), d = local(f).sub(local(lastFocus));
      camera.position.add(d); controls.target.add(d); controls.update();
      lastFocus = f;
    }
    ui.button.textContent = animator.playing ? "\u23F8 pause" : "\u25B6 play";
    if (document.activeElement !== ui.slider) ui.slider.value = tau.toFixed(3);
    ui.label.textContent = `t = ${(info.t0 + tau).toFixed(2)} s / ${(info.t0 + animator.duration).toFixed(2)} s`;
    viewer.set_dirty();
    requestAnimationFrame(tick);
  }
  requestAnimationFrame(tick);
  // start the clock after the first frames are drawn, not while the scene was being built
  requestAnimationFrame(() => requestAnimationFrame(() => animator.play()));

  window.hwpgView = {
    info: info, viewer: viewer,
    play: () => animator.play(), pause: () => animator.pause(),
    seek: (tau) => { animator.seek(tau); showPhase(info.t0 + tau); viewer.render(); },
    time: animationTime, duration: () => animator.duration, playing: () => animator.playing,
    resetCamera: resetCamera,
    setSpeed: (s) => { animator.mixer.timeScale = s; ui.speed.value = String(s); },
  };
})();
