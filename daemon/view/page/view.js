// demtrack live view: draws the Agent from demtrackd's WebSocket stream
// (daemon/view/view_messages.hpp describes the messages), the status
// JSON's devices, outputs and calibration, and a plot of one joint.
//
// World frame as the daemon sends it: +x right, +y forward, +z up, metres,
// origin on the floor below the hips, which the frames stand at the
// scene's hips_height (the hips are not position-tracked). A figure is
// drawn relative to its hips; its group stands at the hips' position.
"use strict";

(function () {
  const STATE_NAMES = ["tracked", "held", "decaying", "invalid", "limit", "fixed"];
  const STATE_COLOURS = [0x3ccf6a, 0xe6d14a, 0xf08a24, 0xe5484d, 0xc45ee8, 0x7d8793];
  const PLOT_WINDOW_S = 10;
  const GHOST_OFFSET_X = 1.1; // m: the target pose stands beside the live Agent

  // What the browser test reads (tests/daemon/view-browser/).
  const view = {
    connected: false,
    frames: 0,
    statusMessages: 0,
    scene: null,
    status: null,
    lastFrame: null,
    ghostPose: "",
    jointPositions() {
      if (!agent) return [];
      agent.group.updateMatrixWorld(true);
      return agent.spheres.map((s) => s.getWorldPosition(new THREE.Vector3()).toArray());
    },
  };
  window.demtrackView = view;

  // ---- three.js scene ----
  const container = document.getElementById("scene");
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  container.appendChild(renderer.domElement);
  const scene3 = new THREE.Scene();
  scene3.background = new THREE.Color(0x0d0f12);
  const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 50);
  camera.up.set(0, 0, 1); // our world is z-up
  camera.position.set(0.55, 3.4, 1.5);
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.set(0.55, 0, 0.95);
  controls.update();
  scene3.add(new THREE.HemisphereLight(0xffffff, 0x404040, 1.0));
  const floor = new THREE.GridHelper(6, 24, 0x556070, 0x2a3038);
  floor.rotation.x = Math.PI / 2; // GridHelper lies in x-z; our floor is x-y
  scene3.add(floor);
  scene3.add(new THREE.AxesHelper(0.5)); // x red (right), y green (forward), z blue (up)

  function resize() {
    const w = container.clientWidth || 640;
    const h = container.clientHeight || 400;
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
  window.addEventListener("resize", resize);
  resize();

  // A drawn skeleton: one sphere per joint, one line per bone, legs drawn
  // in a neutral standing pose (we do not track them).
  function makeFigure(sceneMsg, opacity) {
    const group = new THREE.Group();
    const n = sceneMsg.joints.length;
    const spheres = [];
    const bodyGeom = new THREE.SphereGeometry(0.025, 12, 8);
    const handGeom = new THREE.SphereGeometry(0.007, 8, 6);
    for (let i = 0; i < n; i++) {
      const mat = new THREE.MeshLambertMaterial({
        color: STATE_COLOURS[5], transparent: opacity < 1, opacity });
      const m = new THREE.Mesh(i < 9 ? bodyGeom : handGeom, mat);
      spheres.push(m);
      group.add(m);
    }
    const bones = [];
    for (let i = 0; i < n; i++) if (sceneMsg.joints[i].parent >= 0) bones.push([sceneMsg.joints[i].parent, i]);
    const bonePositions = new Float32Array(bones.length * 6);
    const boneGeom = new THREE.BufferGeometry();
    boneGeom.setAttribute("position", new THREE.BufferAttribute(bonePositions, 3));
    const lines = new THREE.LineSegments(boneGeom,
      new THREE.LineBasicMaterial({ color: 0xb8c4d0, transparent: opacity < 1, opacity }));
    group.add(lines);
    group.add(makeLegs(sceneMsg, opacity));
    group.position.z = sceneMsg.hips_height;
    scene3.add(group);
    return { group, spheres, bones, bonePositions, boneGeom };
  }

  // Anthropometric ratios of stature (Drillis & Contini), hips joint at
  // the origin of the figure's group.
  function makeLegs(sceneMsg, opacity) {
    const H = sceneMsg.height;
    const hip = sceneMsg.hips_height;
    const pts = [];
    for (const side of [-1, 1]) {
      const x = side * 0.05 * H;
      const hipJ = [x, 0, -0.02 * H];
      const knee = [x, 0.005 * H, 0.285 * H - hip];
      const ankle = [x, 0, 0.039 * H - hip];
      const toe = [x, 0.1 * H, -hip];
      pts.push(0, 0, 0, ...hipJ, ...hipJ, ...knee, ...knee, ...ankle, ...ankle, ...toe);
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(new Float32Array(pts), 3));
    return new THREE.LineSegments(g,
      new THREE.LineBasicMaterial({ color: STATE_COLOURS[5], transparent: opacity < 1, opacity }));
  }

  function placeFigure(fig, positions, states) {
    for (let i = 0; i < fig.spheres.length; i++) {
      const p = positions[i];
      fig.spheres[i].position.set(p[0], p[1], p[2]);
      if (states) fig.spheres[i].material.color.setHex(STATE_COLOURS[states[i]] ?? STATE_COLOURS[3]);
    }
    let k = 0;
    for (const [a, b] of fig.bones) {
      const pa = positions[a], pb = positions[b];
      fig.bonePositions.set(pa, k);
      fig.bonePositions.set(pb, k + 3);
      k += 6;
    }
    fig.boneGeom.attributes.position.needsUpdate = true;
    fig.boneGeom.computeBoundingSphere();
  }

  // ---- the ghost: the Agent in the calibration step's target pose ----
  // Rest pose: T-pose, palms down, every joint frame aligned with the body
  // frame. "Down" for a left limb is −angle about +y, for a right limb +angle.
  function ghostRotations(sceneMsg, pose) {
    const names = sceneMsg.joints.map((j) => j.name);
    const rot = names.map(() => new THREE.Quaternion());
    const Y = new THREE.Vector3(0, 1, 0), Z = new THREE.Vector3(0, 0, 1);
    const set = (name, axis, angle) => {
      const i = names.indexOf(name);
      if (i >= 0) rot[i].setFromAxisAngle(axis, angle);
    };
    const armsDown = pose !== "t_pose" && pose !== "mag_rotation";
    const fingers = ["index", "middle", "ring", "little"];
    for (const [side, sign] of [["left", -1], ["right", 1]]) {
      if (armsDown) set(side + "_upper_arm", Y, sign * Math.PI / 2);
      if (pose === "elbow_flexion") set(side + "_forearm", Z, sign * Math.PI / 2);
      let curl = 0;
      if (pose === "hand_grip") curl = 0.6;
      if (pose === "hand_fist") curl = 1.45;
      fingers.forEach((f, k) => {
        for (const part of ["proximal", "intermediate", "distal"]) {
          set(`${side}_${f}_${part}`, Y, sign * curl);
        }
        if (pose === "hand_spread") set(`${side}_${f}_proximal`, Z, -sign * (k - 1.5) * 0.22);
      });
      if (curl > 0) set(`${side}_thumb_proximal`, Y, sign * curl * 0.5);
    }
    return rot;
  }

  // Forward kinematics from rest offsets and local rotations (parents
  // first, whatever the flat order: OpenXR lists the palm before the wrist).
  function forward(sceneMsg, local) {
    const n = sceneMsg.joints.length;
    const pos = new Array(n), q = new Array(n);
    const visit = (i) => {
      if (pos[i]) return;
      const j = sceneMsg.joints[i];
      const rest = new THREE.Vector3(...j.rest);
      if (j.parent < 0) {
        pos[i] = rest; q[i] = local[i].clone();
        return;
      }
      visit(j.parent);
      pos[i] = rest.applyQuaternion(q[j.parent]).add(pos[j.parent]);
      q[i] = q[j.parent].clone().multiply(local[i]);
    };
    for (let i = 0; i < n; i++) visit(i);
    // Relative to the hips joint, as placeFigure draws.
    const hips = pos[0].clone();
    return pos.map((p) => p.sub(hips).toArray());
  }

  let agent = null;
  let ghost = null;

  function showGhost(pose) {
    if (!ghost || view.ghostPose === pose) return;
    view.ghostPose = pose;
    ghost.group.visible = pose !== "";
    if (pose === "") return;
    placeFigure(ghost, forward(view.scene, ghostRotations(view.scene, pose)), null);
  }

  // ---- the joint plot ----
  const select = document.getElementById("joint-select");
  const history = []; // {t, e:[3], r:[3]}
  let plotJoint = 0;
  select.addEventListener("change", () => {
    plotJoint = Number(select.value);
    history.length = 0;
  });

  function drawPlot(canvas, key, unitScale) {
    const ctx = canvas.getContext("2d");
    const w = canvas.width, h = canvas.height;
    ctx.fillStyle = "#0d0f12";
    ctx.fillRect(0, 0, w, h);
    ctx.strokeStyle = "#2a3038";
    ctx.beginPath(); ctx.moveTo(0, h / 2); ctx.lineTo(w, h / 2); ctx.stroke();
    if (history.length < 2) return;
    const tEnd = history[history.length - 1].t;
    let max = 1e-6;
    for (const s of history) for (const v of s[key]) max = Math.max(max, Math.abs(v * unitScale));
    const colours = ["#ff6b6b", "#51cf66", "#4dabf7"];
    for (let c = 0; c < 3; c++) {
      ctx.strokeStyle = colours[c];
      ctx.beginPath();
      history.forEach((s, k) => {
        const x = w * (1 - (tEnd - s.t) / PLOT_WINDOW_S);
        const y = h / 2 - (s[key][c] * unitScale / max) * (h / 2 - 4);
        if (k === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
      });
      ctx.stroke();
    }
    ctx.fillStyle = "#9fb3c8";
    ctx.fillText(`±${max.toFixed(1)}`, 4, 12);
  }

  // ---- tables and calibration ----
  const text = (s) => document.createTextNode(s == null ? "" : String(s));
  function fillTable(id, rows) {
    const body = document.querySelector(`#${id} tbody`);
    body.replaceChildren(...rows.map((cells) => {
      const tr = document.createElement("tr");
      for (const c of cells) {
        const td = document.createElement("td");
        if (typeof c === "object" && c !== null) {
          td.className = c.cls || "";
          td.appendChild(text(c.text));
        } else {
          td.appendChild(text(c));
        }
        tr.appendChild(td);
      }
      return tr;
    }));
  }

  let lastOutputs = null; // {at, frames by name}
  function showStatus(s) {
    view.status = s;
    document.getElementById("summary").textContent =
      `${s.source} · ${Number(s.frame_rate_hz || 0).toFixed(0)} frames/s · up ${Math.floor(s.uptime_s || 0)} s`;
    fillTable("devices", (s.devices || []).map((d) => [
      d.slot, d.device_id, d.state, Number(d.rate_hz || 0).toFixed(0), d.drops,
      { text: d.last_error || d.reason, cls: d.last_error ? "err" : "" },
    ]));
    const now = performance.now() / 1000;
    const rates = {};
    if (lastOutputs && now > lastOutputs.at) {
      for (const o of s.outputs || []) {
        const before = lastOutputs.frames[o.name];
        if (before !== undefined) rates[o.name] = (o.frames - before) / (now - lastOutputs.at);
      }
    }
    lastOutputs = { at: now, frames: Object.fromEntries((s.outputs || []).map((o) => [o.name, o.frames])) };
    fillTable("outputs", (s.outputs || []).map((o) => [
      o.name, rates[o.name] === undefined ? "…" : rates[o.name].toFixed(0),
      { text: o.receiver || (o.errors > 0 ? o.last_error : "ok"), cls: o.receiver ? "err" : "ok" },
      o.dropped, o.errors,
    ]));
    const c = s.calibration || {};
    const running = c.state === "running";
    document.getElementById("calib-state").textContent =
      running ? `running — step ${c.step_number} of ${c.steps}` : c.state;
    document.getElementById("calib-step").textContent = running ? c.step : "";
    document.getElementById("calib-countdown").textContent =
      running ? `${Math.ceil(c.step_remaining_s || 0)} s` : "";
    document.getElementById("calib-progress").style.width = `${running ? (c.progress || 0) * 100 : 0}%`;
    const msgs = document.getElementById("calib-messages");
    msgs.replaceChildren(...(c.messages || []).map((m) => {
      const li = document.createElement("li");
      li.appendChild(text(m));
      return li;
    }));
    // After a plan: per IMU its result and the mounting solve's residual
    // (the largest unexplained angle over the poses), or why there is none.
    fillTable("calib-segments", (c.segments || []).map((g) => [
      g.segment, g.slot,
      { text: g.calibrated ? "calibrated" : "not calibrated", cls: g.calibrated ? "ok" : "err" },
      g.residual_deg == null ? { text: g.note || "–", cls: "" } : Number(g.residual_deg).toFixed(1),
    ]));
    document.getElementById("btn-calibrate").disabled = running;
    document.getElementById("btn-reset").disabled = running;
    showGhost(running ? c.pose || "" : "");
  }

  async function control(path) {
    const reply = document.getElementById("control-reply");
    try {
      const r = await fetch(path, { method: "POST" });
      const body = await r.json();
      reply.textContent = body.ok ? "started" : body.reason;
      reply.className = body.ok ? "ok" : "bad";
    } catch (e) {
      reply.textContent = `no answer: ${e}`;
      reply.className = "bad";
    }
  }
  document.getElementById("btn-calibrate").addEventListener("click", () => control("api/calibrate"));
  document.getElementById("btn-reset").addEventListener("click", () => control("api/reset-heading"));

  // ---- the stream ----
  function onScene(msg) {
    view.scene = msg;
    if (agent) scene3.remove(agent.group);
    if (ghost) scene3.remove(ghost.group);
    agent = makeFigure(msg, 1);
    ghost = makeFigure(msg, 0.35);
    ghost.group.position.x = GHOST_OFFSET_X;
    ghost.group.visible = false;
    view.ghostPose = null;
    showGhost("");
    select.replaceChildren(...msg.joints.map((j, i) => {
      const o = document.createElement("option");
      o.value = i;
      o.textContent = j.name;
      return o;
    }));
    plotJoint = Math.max(0, msg.joints.findIndex((j) => j.name === "left_forearm"));
    select.value = plotJoint;
  }

  function onFrame(msg) {
    if (!agent) return;
    view.frames++;
    view.lastFrame = msg;
    const h = msg.j[0];
    agent.group.position.set(h[0], h[1], h[2]);
    placeFigure(agent, msg.j.map((j) => [j[0] - h[0], j[1] - h[1], j[2] - h[2]]),
      msg.j.map((j) => j[7]));
    const j = msg.j[plotJoint];
    if (j) {
      history.push({ t: msg.t, e: [j[8], j[9], j[10]], r: [j[11], j[12], j[13]] });
      while (history.length && msg.t - history[0].t > PLOT_WINDOW_S) history.shift();
    }
  }

  function connect() {
    const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
    const state = document.getElementById("ws-state");
    ws.onopen = () => {
      view.connected = true;
      state.textContent = "live";
      state.className = "ok";
    };
    ws.onclose = () => {
      view.connected = false;
      state.textContent = "disconnected — retrying";
      state.className = "bad";
      setTimeout(connect, 1000);
    };
    ws.onmessage = (ev) => {
      const msg = JSON.parse(ev.data);
      if (msg.type === "scene") onScene(msg);
      else if (msg.type === "frame") onFrame(msg);
      else if (msg.type === "status") {
        view.statusMessages++;
        showStatus(msg.status);
      }
    };
  }

  const DEG = 180 / Math.PI;
  function animate() {
    requestAnimationFrame(animate);
    controls.update();
    renderer.render(scene3, camera);
    drawPlot(document.getElementById("plot-angles"), "e", DEG);
    drawPlot(document.getElementById("plot-rates"), "r", DEG);
  }

  view.stateNames = STATE_NAMES;
  connect();
  animate();
})();
