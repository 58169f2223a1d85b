// report.html application: reads the run from #run-data, builds the 3D view (three.js), the
// plots (uPlot) linked to the time slider, and the tables. Nothing is fetched.
(function () {
  "use strict";
  const run = JSON.parse(document.getElementById("run-data").textContent);
  const T = run.time;
  const N = T.length;
  const S = run.scene;
  const $ = (id) => document.getElementById(id);
  const JOINTS = ["R1", "R2", "R3", "P1", "P2", "P3", "S1", "S2", "S3"];
  const state = { frame: 0, renders: 0, ready: false, webgl: false };
  window.rps3Report = state;

  const num = (v, digits) => {
    if (v === null || v === undefined || !isFinite(v)) return "—";
    const a = Math.abs(v);
    if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(3);
    return v.toFixed(digits === undefined ? (a >= 100 ? 1 : a >= 1 ? 3 : 4) : digits);
  };
  const el = (tag, attrs, text) => {
    const e = document.createElement(tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  };

  // ---- header and failures ----
  $("title").textContent = run.title;
  $("subtitle").textContent = `rps3 ${run.tool_version} · ${run.command} · ${N} samples, t = ${num(T[0])} … ${num(T[N - 1])} s · exit code ${run.exit_code}`;
  const failures = run.events.filter((e) => e.kind === "failure");
  if (failures.length > 0) {
    const box = $("failures");
    box.hidden = false;
    box.appendChild(el("h2", {}, `${failures.length} failed sample${failures.length > 1 ? "s" : ""} (exit code ${run.exit_code})`));
    const ul = el("ul");
    for (const f of failures.slice(0, 20)) ul.appendChild(el("li", {}, f.message));
    if (failures.length > 20) ul.appendChild(el("li", {}, `… and ${failures.length - 20} more (see Events)`));
    box.appendChild(ul);
  }

  // ---- 3D view ----
  const view = $("view3d");
  let renderer = null, scene3 = null, camera = null, controls = null;
  const parts = {};
  const size = Math.max(...S.base_joints.map((r) => Math.hypot(r[0], r[1], r[2])), 0.1);
  const rc = 0.045 * size; // cylinder radius
  const SHARE_LO = [0.93, 0.93, 0.93], SHARE_HI = [0.65, 0.06, 0.08];
  const STATE_COL = { sliding: "#5e9ed6", at_rest: "#f4a300", stuck: "#d7191c", failed: "#9e9e9e" };
  const LOAD_COL = "#111111", REACTION_COL = "#008080";

  function shareColour(s) {
    const k = Math.max(0, Math.min(1, s));
    return SHARE_LO.map((a, i) => a + (SHARE_HI[i] - a) * k);
  }

  function legend3d() {
    const box = $("legend3d");
    box.textContent = "";
    const mode = $("colour").value;
    if (mode === "share") {
      const ramp = el("span", { class: "ramp" });
      const c = (v) => `rgb(${shareColour(v).map((x) => Math.round(255 * x)).join(",")})`;
      ramp.style.background = `linear-gradient(to right, ${c(0)}, ${c(0.5)}, ${c(1)})`;
      box.append("joint colour: share of the friction dissipation 0 ", ramp, " 100 %");
    } else {
      for (const [k, label] of [["sliding", "sliding"], ["at_rest", "at rest (speed below 1e-6)"], ["stuck", "stuck"], ["failed", "no solution"]]) {
        const s = el("span");
        const sw = el("span", { class: "sw" });
        sw.style.background = STATE_COL[k];
        s.append(sw, label);
        box.appendChild(s);
      }
    }
    const l = el("span");
    const sw = el("span", { class: "sw" });
    sw.style.background = LOAD_COL;
    l.append(sw, "load force at O2");
    const r = el("span");
    const sw2 = el("span", { class: "sw" });
    sw2.style.background = REACTION_COL;
    r.append(sw2, "joint reaction forces");
    box.append(l, r);
  }

  function initThree() {
    const THREE = window.THREE;
    try {
      renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    } catch (e) {
      view.textContent = "The 3D view needs WebGL, which this browser does not provide.";
      console.warn("rps3 report: no WebGL", e);
      return;
    }
    state.webgl = true;
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.setSize(view.clientWidth, view.clientHeight);
    renderer.setClearColor(0xf7f7f5, 1);
    view.appendChild(renderer.domElement);
    scene3 = new THREE.Scene();
    camera = new THREE.PerspectiveCamera(38, view.clientWidth / view.clientHeight, 0.01 * size, 50 * size);
    camera.up.set(0, 0, 1);
    const o = S.o2[0];
    const target = new THREE.Vector3(0, 0, 0.45 * o[2]);
    camera.position.set(target.x + 2.2 * size, target.y - 3.0 * size, target.z + 1.3 * size);
    controls = new THREE.OrbitControls(camera, renderer.domElement);
    controls.target.copy(target);
    controls.update();
    controls.addEventListener("change", render);
    scene3.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2.0));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(1, -1.5, 2);
    scene3.add(sun);
    const grid = new THREE.GridHelper(4 * size, 16, 0xcccccc, 0xe2e2e2);
    grid.rotation.x = Math.PI / 2;
    scene3.add(grid);
    scene3.add(new THREE.AxesHelper(0.3 * size));

    const mat = (c, extra) => new THREE.MeshStandardMaterial(Object.assign({ color: c, roughness: 0.6, metalness: 0.1 }, extra || {}));
    // Base: the triangle through R1..R3.
    const bg = new THREE.BufferGeometry();
    bg.setAttribute("position", new THREE.Float32BufferAttribute(S.base_joints.flat(), 3));
    bg.computeVertexNormals();
    scene3.add(new THREE.Mesh(bg, mat(0x9a9a9a, { side: THREE.DoubleSide, transparent: true, opacity: 0.55 })));
    // Platform: the triangle through S1..S3, updated per frame.
    const pg = new THREE.BufferGeometry();
    pg.setAttribute("position", new THREE.Float32BufferAttribute(new Float32Array(9), 3));
    parts.platformMat = mat(0x8fb3d9, { side: THREE.DoubleSide, transparent: true, opacity: 0.8 });
    parts.platform = new THREE.Mesh(pg, parts.platformMat);
    scene3.add(parts.platform);
    const eg = new THREE.BufferGeometry();
    eg.setAttribute("position", new THREE.Float32BufferAttribute(new Float32Array(12), 3));
    parts.edges = new THREE.Line(eg, new THREE.LineBasicMaterial({ color: 0x2a4d73 }));
    scene3.add(parts.edges);
    parts.o2 = new THREE.Mesh(new THREE.SphereGeometry(0.4 * rc, 16, 12), mat(0x2a4d73));
    scene3.add(parts.o2);
    parts.legs = [];
    parts.joints = [];
    const cylG = new THREE.CylinderGeometry(1, 1, 1, 24);
    for (let n = 0; n < 3; n++) {
      const cyl = new THREE.Mesh(cylG, mat(0x6b6b6b));
      const rod = new THREE.Mesh(cylG, mat(0xc9c9c9, { metalness: 0.5, roughness: 0.3 }));
      scene3.add(cyl, rod);
      parts.legs.push({ cyl, rod });
    }
    // Joints: revolute R_n (short cylinder along a_n), prismatic P_n (ring at the cylinder's
    // mouth), spherical S_n (ball). Each has its own material (its colour changes).
    for (let j = 0; j < 9; j++) {
      let g;
      if (j < 3) g = new THREE.CylinderGeometry(1.2 * rc, 1.2 * rc, 4 * rc, 24);
      else if (j < 6) g = new THREE.TorusGeometry(1.35 * rc, 0.45 * rc, 12, 32);
      else g = new THREE.SphereGeometry(1.5 * rc, 24, 16);
      const m = new THREE.Mesh(g, mat(0xdddddd));
      scene3.add(m);
      parts.joints.push(m);
    }
    for (let n = 0; n < 3; n++) {
      const a = S.revolute_axes[n];
      parts.joints[n].position.set(...S.base_joints[n]);
      parts.joints[n].quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), new THREE.Vector3(...a).normalize());
    }
    // Arrows: load at O2 and the nine reactions.
    let fmax = 1e-12;
    for (const f of S.load_force) fmax = Math.max(fmax, Math.hypot(...f));
    parts.loadScale = (0.5 * size) / fmax;
    parts.load = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 0.1, LOAD_COL, 0.08 * size, 0.04 * size);
    scene3.add(parts.load);
    let rmax = 1e-12;
    for (const r of S.reactions) if (r) for (const v of r) rmax = Math.max(rmax, Math.hypot(...v));
    parts.reactionScale = (0.4 * size) / rmax;
    parts.reactions = [];
    for (let j = 0; j < 9; j++) {
      const a = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 0.1, REACTION_COL, 0.05 * size, 0.025 * size);
      a.visible = false;
      scene3.add(a);
      parts.reactions.push(a);
    }
    new ResizeObserver(() => {
      renderer.setSize(view.clientWidth, view.clientHeight);
      camera.aspect = view.clientWidth / Math.max(1, view.clientHeight);
      camera.updateProjectionMatrix();
      render();
    }).observe(view);
  }

  function place(mesh, a, b, radius) {
    const THREE = window.THREE;
    const A = new THREE.Vector3(...a), B = new THREE.Vector3(...b);
    const d = B.clone().sub(A);
    const len = Math.max(d.length(), 1e-9);
    mesh.position.copy(A).addScaledVector(d, 0.5);
    mesh.scale.set(radius, len, radius);
    mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), d.normalize());
  }

  function setArrow(arrow, origin, v, scale) {
    const THREE = window.THREE;
    const len = Math.hypot(...v) * scale;
    if (!(len > 1e-9)) { arrow.visible = false; return false; }
    arrow.position.set(...origin);
    arrow.setDirection(new THREE.Vector3(...v).normalize());
    arrow.setLength(len, Math.min(0.08 * size, 0.4 * len), Math.min(0.04 * size, 0.2 * len));
    return true;
  }

  function updateScene(i) {
    if (!renderer) return;
    const s = S.spherical[i];
    const ok = S.ok[i];
    const pos = parts.platform.geometry.attributes.position;
    for (let n = 0; n < 3; n++) pos.setXYZ(n, ...s[n]);
    pos.needsUpdate = true;
    parts.platform.geometry.computeVertexNormals();
    const ep = parts.edges.geometry.attributes.position;
    for (let n = 0; n < 4; n++) ep.setXYZ(n, ...s[n % 3]);
    ep.needsUpdate = true;
    parts.platformMat.color.set(ok ? 0x8fb3d9 : 0xbdbdbd);
    parts.o2.position.set(...S.o2[i]);
    const mode = $("colour").value;
    for (let n = 0; n < 3; n++) {
      const R = S.base_joints[n], Sn = s[n];
      const d = [Sn[0] - R[0], Sn[1] - R[1], Sn[2] - R[2]];
      const rho = Math.max(Math.hypot(...d), 1e-9);
      const u = d.map((x) => x / rho);
      const mouth = R.map((x, k) => x + S.cylinder_length * u[k]);
      const rodEnd = Sn.map((x, k) => x - S.rod_length * u[k]);
      place(parts.legs[n].cyl, R, mouth, rc);
      place(parts.legs[n].rod, rodEnd, Sn, 0.55 * rc);
      const ring = parts.joints[3 + n];
      ring.position.set(...mouth);
      ring.quaternion.setFromUnitVectors(new window.THREE.Vector3(0, 0, 1), new window.THREE.Vector3(...u));
      parts.joints[6 + n].position.set(...Sn);
    }
    const jointPos = (j) => (j < 3 ? S.base_joints[j] : j < 6 ? parts.joints[j].position.toArray() : s[j - 6]);
    for (let j = 0; j < 9; j++) {
      const m = parts.joints[j].material;
      if (mode === "share") {
        if (S.joint_state[i][j] === "failed") m.color.set(STATE_COL.failed);
        else m.color.setRGB(...shareColour(S.friction_share[i][j]));
      } else m.color.set(STATE_COL[S.joint_state[i][j]] || STATE_COL.failed);
    }
    parts.load.visible = $("loadarrow").checked && setArrow(parts.load, S.o2[i], S.load_force[i], parts.loadScale);
    const showR = $("reactions").checked && S.reactions[i];
    for (let j = 0; j < 9; j++) {
      parts.reactions[j].visible = !!showR && setArrow(parts.reactions[j], jointPos(j), S.reactions[i][j], parts.reactionScale);
    }
  }

  function render() {
    if (!renderer) return;
    renderer.render(scene3, camera);
    state.renders++;
  }

  // ---- plots ----
  const plots = [];
  const cursorPlugin = {
    hooks: {
      draw: [
        (u) => {
          const x = u.valToPos(T[state.frame], "x", true);
          const ctx = u.ctx;
          ctx.save();
          ctx.strokeStyle = "#be3c78";
          ctx.lineWidth = 2 * (window.devicePixelRatio || 1);
          ctx.beginPath();
          ctx.moveTo(x, u.bbox.top);
          ctx.lineTo(x, u.bbox.top + u.bbox.height);
          ctx.stroke();
          ctx.restore();
          // The read-outs follow the slider while the pointer is not over the plot.
          if (!(u.cursor.left >= 0)) u.setLegend({ idx: state.frame });
        },
      ],
    },
  };

  function initPlots() {
    const host = $("plots");
    const width = () => Math.max(320, host.clientWidth - 10);
    run.plots.forEach((p, k) => {
      const box = el("div", { class: "plot", id: `plot-${k}` });
      box.appendChild(el("h3", {}, p.title + (p.unit ? ` (${p.unit})` : "")));
      if (p.note) box.appendChild(el("p", {}, p.note));
      const chart = el("div");
      box.appendChild(chart);
      host.appendChild(box);
      const unit = p.unit ? " " + p.unit : "";
      const opts = {
        width: width(),
        height: 190,
        plugins: [cursorPlugin],
        scales: { x: { time: false } },
        cursor: { drag: { x: true, y: false } },
        legend: { live: true },
        series: [{ label: "t", value: (u, v) => (v == null ? "—" : num(v, 4) + " s") }].concat(
          p.lines.map((l) => ({
            label: l.label,
            stroke: l.color,
            width: 1.6,
            dash: l.dash && l.dash.length ? l.dash : undefined,
            spanGaps: false,
            value: (u, v) => (v == null ? "—" : num(v) + unit),
          }))
        ),
        axes: [{ label: "t (s)", size: 40 }, { label: p.unit || "", size: 76 }],
      };
      const data = [T].concat(p.lines.map((l) => l.values));
      const u = new window.uPlot(opts, data, chart);
      u.over.addEventListener("click", () => {
        if (u.cursor.idx != null) setFrame(u.cursor.idx);
      });
      plots.push(u);
    });
    new ResizeObserver(() => plots.forEach((u) => u.setSize({ width: width(), height: 190 }))).observe(host);
  }

  // ---- tables ----
  function table(section) {
    const t = el("table");
    t.appendChild(el("caption", {}, section.title));
    for (const [k, v] of section.rows) {
      const tr = el("tr");
      tr.append(el("th", { scope: "row" }, k), el("td", {}, v));
      t.appendChild(tr);
    }
    return t;
  }
  function initTables() {
    for (const s of run.summary) $("summary").appendChild(table(s));
    for (const s of run.diagnostics) $("diagnostics").appendChild(table(s));
    const ev = run.events;
    if (ev.length === 0) $("events").textContent = "none";
    else {
      const t = el("table");
      const h = el("tr");
      h.append(el("th", {}, "t (s)"), el("th", {}, "joint"), el("th", {}, "kind"), el("th", {}, "what"));
      t.appendChild(h);
      for (const e of ev.slice(0, 500)) {
        const tr = el("tr", { class: "seek" + (e.kind === "failure" ? " failure" : "") });
        tr.append(el("td", {}, num(e.t, 4)), el("td", {}, e.joint), el("td", {}, e.kind), el("td", {}, e.message));
        tr.addEventListener("click", () => setFrame(nearest(e.t)));
        t.appendChild(tr);
      }
      $("events").appendChild(t);
      if (ev.length > 500) $("events").appendChild(el("p", {}, `… ${ev.length - 500} more in the CSV/JSON`));
    }
    for (const f of run.files) {
      const li = el("li");
      li.append(el("a", { href: f.href }, f.href), " — " + f.description);
      $("files").appendChild(li);
    }
    $("config").textContent = run.config;
  }

  // ---- time ----
  function nearest(t) {
    let lo = 0, hi = N - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (T[mid] <= t) lo = mid; else hi = mid;
    }
    return Math.abs(T[hi] - t) < Math.abs(T[lo] - t) ? hi : lo;
  }
  const slider = $("time");
  slider.max = String(Math.max(0, N - 1));
  let simT = T[0];
  function setFrame(i, fromPlayback) {
    i = Math.max(0, Math.min(N - 1, i | 0));
    state.frame = i;
    if (!fromPlayback) simT = T[i];
    slider.value = String(i);
    $("tnow").textContent = `t = ${num(T[i], 3)} s`;
    const fail = run.events.find((e) => e.kind === "failure" && Math.abs(e.t - T[i]) < 1e-12);
    const sample = $("sample");
    sample.className = "sample" + (S.ok[i] && !fail ? "" : " bad");
    sample.textContent = fail ? fail.message : S.ok[i] ? `sample ${i + 1} of ${N}` : `sample ${i + 1}: no solution`;
    updateScene(i);
    render();
    for (const u of plots) u.redraw(false, false);
  }
  const play = $("play");
  let playing = false, last = null;
  function setPlaying(p) {
    playing = p;
    play.textContent = p ? "⏸ Pause" : "▶ Play";
    play.setAttribute("aria-label", p ? "pause" : "play");
    play.setAttribute("aria-pressed", p ? "true" : "false");
    last = null;
    if (p) requestAnimationFrame(tick);
  }
  function tick(ts) {
    if (!playing) return;
    if (last !== null) {
      simT += ((ts - last) / 1000) * parseFloat($("speed").value);
      if (simT > T[N - 1]) simT = T[0] + ((simT - T[0]) % Math.max(T[N - 1] - T[0], 1e-9));
      setFrame(nearest(simT), true);
    }
    last = ts;
    requestAnimationFrame(tick);
  }
  play.addEventListener("click", () => setPlaying(!playing));
  slider.addEventListener("input", () => setFrame(parseInt(slider.value, 10)));
  $("colour").addEventListener("change", () => { legend3d(); setFrame(state.frame); });
  $("reactions").addEventListener("change", () => setFrame(state.frame));
  $("loadarrow").addEventListener("change", () => setFrame(state.frame));

  // Forward dynamics and control: joints open coloured by stuck / sliding / at rest.
  if (run.command === "forward" || run.command === "control") $("colour").value = "state";
  initThree();
  legend3d();
  initPlots();
  initTables();
  setFrame(0);
  state.tEnd = T[N - 1];
  state.ready = true;
})();
