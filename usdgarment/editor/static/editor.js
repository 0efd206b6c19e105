// usdgarment sketch editor: strokes over the front and back views of the mannequin.
// Page coordinates are the drawing sheet's millimetres (one SVG user unit = 1 mm);
// the server converts them to world centimetres.
"use strict";
(function () {
  const SVGNS = "http://www.w3.org/2000/svg";
  const TOKEN = document.querySelector('meta[name="usdgarment-token"]').content;
  const svg = document.getElementById("canvas");
  const gStrokes = document.getElementById("strokes");
  const gHandles = document.getElementById("handles");
  const notes = document.getElementById("notes");
  const $ = (id) => document.getElementById(id);

  const state = { sheet: null, name: "", settings: {}, strokes: [] };
  let mode = "draw";
  let selected = -1;
  let history = [];
  let errors = []; // {stroke, message}
  let drag = null; // {type: "draw"|"point"|"pan", ...}
  let polling = null;

  // -- coordinates -------------------------------------------------------------
  function toPage(evt) {
    const p = svg.createSVGPoint();
    p.x = evt.clientX;
    p.y = evt.clientY;
    const q = p.matrixTransform(svg.getScreenCTM().inverse());
    return [q.x, q.y];
  }
  function pageToClient(x, y) {
    const p = svg.createSVGPoint();
    p.x = x;
    p.y = y;
    const q = p.matrixTransform(svg.getScreenCTM());
    return [q.x, q.y];
  }
  function pxPerMm() {
    return svg.getScreenCTM().a;
  }
  function viewOf(side) {
    return state.sheet.views[side];
  }
  function sideAt(x, y) {
    for (const side of ["front", "back"]) {
      const [vx, vy, w, h] = viewOf(side);
      if (x >= vx && x <= vx + w && y >= vy && y <= vy + h) return side;
    }
    return null;
  }
  function clampTo(side, p) {
    const [vx, vy, w, h] = viewOf(side);
    return [Math.min(Math.max(p[0], vx), vx + w), Math.min(Math.max(p[1], vy), vy + h)];
  }
  function x0(side) {
    return side === "front" ? state.sheet.front_x0 : state.sheet.back_x0;
  }
  function setView(x, y, w, h) {
    svg.setAttribute("viewBox", `${x} ${y} ${w} ${h}`);
    render();
  }
  function fit() {
    setView(0, 0, state.sheet.width, state.sheet.height);
  }

  // -- history -----------------------------------------------------------------
  function snapshot() {
    history.push(JSON.stringify(state.strokes));
    if (history.length > 300) history.shift();
  }
  function undo() {
    if (!history.length) return say("nothing to undo");
    state.strokes = JSON.parse(history.pop());
    selected = Math.min(selected, state.strokes.length - 1);
    render();
  }

  // -- naming ------------------------------------------------------------------
  function uniqueName(base) {
    const used = new Set(state.strokes.map((s) => s.name));
    if (!used.has(base)) return base;
    for (let k = 2; ; k++) if (!used.has(`${base}_${k}`)) return `${base}_${k}`;
  }
  function mirrorName(name) {
    const swaps = [["left", "right"], ["right", "left"]];
    for (const [a, b] of swaps) {
      const re = new RegExp(`(^|_)${a}($|_)`);
      if (re.test(name)) return uniqueName(name.replace(re, `$1${b}$2`));
    }
    return uniqueName(`${name}_mirror`);
  }

  // -- drawing the page --------------------------------------------------------
  function el(name, attrs) {
    const e = document.createElementNS(SVGNS, name);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    return e;
  }
  function render() {
    const bad = new Set(errors.map((e) => e.stroke));
    gStrokes.replaceChildren();
    state.strokes.forEach((s, i) => {
      const cls = ["stroke", s.kind];
      if (i === selected) cls.push("selected");
      if (bad.has(s.name)) cls.push("error");
      const line = el("polyline", {
        points: s.points.map((p) => p.join(",")).join(" "),
        class: cls.join(" "),
        "vector-effect": "non-scaling-stroke",
        "data-name": s.name,
        id: `stroke-${s.name}`,
      });
      gStrokes.appendChild(line);
    });
    gHandles.replaceChildren();
    if (selected >= 0 && mode !== "draw") {
      const s = state.strokes[selected];
      const r = 4 / pxPerMm();
      s.points.forEach((p, j) => {
        const end = j === 0 || j === s.points.length - 1;
        gHandles.appendChild(
          el("circle", { cx: p[0], cy: p[1], r: end ? 1.3 * r : r, class: end ? "handle end" : "handle" })
        );
      });
    }
    renderNotes();
    renderForm();
  }
  function renderNotes() {
    notes.replaceChildren();
    const box = notes.getBoundingClientRect();
    for (const e of errors) {
      const s = state.strokes.find((t) => t.name === e.stroke);
      if (!s) continue;
      const mid = s.points[Math.floor(s.points.length / 2)];
      const [cx, cy] = pageToClient(mid[0], mid[1]);
      const div = document.createElement("div");
      div.className = "note";
      div.id = `note-${s.name}`;
      div.textContent = `${s.name}: ${e.message}`;
      div.style.left = `${cx - box.left}px`;
      div.style.top = `${cy - box.top}px`;
      notes.appendChild(div);
    }
  }
  function renderForm() {
    const s = state.strokes[selected];
    $("stroke-none").hidden = !!s;
    $("stroke-form").hidden = !s;
    if (s) {
      $("stroke-name").value = s.name;
      $("stroke-kind").value = s.kind;
      $("stroke-side").value = s.side;
      $("stroke-pin").checked = !!s.pin;
    }
  }
  function say(text, cls) {
    const div = document.createElement("div");
    div.textContent = text;
    if (cls) div.className = cls;
    $("messages").replaceChildren(div);
    $("status").textContent = text;
  }

  // -- picking -----------------------------------------------------------------
  function nearestPoint(p, maxPx) {
    const lim = maxPx / pxPerMm();
    let best = null;
    let bestD = lim;
    const order = selected >= 0 ? [selected, ...state.strokes.keys()] : [...state.strokes.keys()];
    for (const i of order) {
      state.strokes[i].points.forEach((q, j) => {
        const d = Math.hypot(q[0] - p[0], q[1] - p[1]);
        if (d < bestD - 1e-9) {
          bestD = d;
          best = { i, j };
        }
      });
      if (best && i === selected && order[0] === selected) return best; // the selected one first
    }
    return best;
  }
  function nearestStroke(p, maxPx) {
    const lim = maxPx / pxPerMm();
    let best = -1;
    let bestD = lim;
    state.strokes.forEach((s, i) => {
      for (let j = 0; j + 1 < s.points.length; j++) {
        const a = s.points[j];
        const b = s.points[j + 1];
        const ab = [b[0] - a[0], b[1] - a[1]];
        const L2 = ab[0] * ab[0] + ab[1] * ab[1] || 1e-12;
        const t = Math.max(0, Math.min(1, ((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / L2));
        const d = Math.hypot(a[0] + t * ab[0] - p[0], a[1] + t * ab[1] - p[1]);
        if (d < bestD) {
          bestD = d;
          best = i;
        }
      }
    });
    return best;
  }

  // -- pointer -----------------------------------------------------------------
  svg.addEventListener("pointerdown", (evt) => {
    if (evt.button !== 0 && evt.button !== 1) return;
    const p = toPage(evt);
    svg.setPointerCapture(evt.pointerId);
    if (evt.button === 1 || (mode === "draw" && evt.shiftKey)) {
      drag = { type: "pan", start: [evt.clientX, evt.clientY], box: svg.viewBox.baseVal };
      drag.box = { x: drag.box.x, y: drag.box.y, w: drag.box.width, h: drag.box.height };
      return;
    }
    if (mode === "draw") {
      const side = sideAt(p[0], p[1]);
      if (!side) return say("start a stroke inside the front or the back view", "error");
      snapshot();
      const kind = document.querySelector('input[name="kind"]:checked').value;
      state.strokes.push({ name: uniqueName(`${kind}_1`), kind, side, pin: false, points: [p] });
      selected = state.strokes.length - 1;
      drag = { type: "draw", side };
      render();
    } else if (mode === "move") {
      const hit = nearestPoint(p, 8);
      if (hit) {
        snapshot();
        selected = hit.i;
        drag = { type: "point", i: hit.i, j: hit.j };
      } else {
        const i = nearestStroke(p, 6);
        selected = i;
        if (i < 0) {
          const b = svg.viewBox.baseVal;
          drag = { type: "pan", start: [evt.clientX, evt.clientY], box: { x: b.x, y: b.y, w: b.width, h: b.height } };
        }
      }
      render();
    } else if (mode === "delete") {
      const hit = nearestPoint(p, 8);
      if (!hit) return;
      snapshot();
      const s = state.strokes[hit.i];
      s.points.splice(hit.j, 1);
      if (s.points.length < 2) {
        state.strokes.splice(hit.i, 1);
        selected = -1;
      } else selected = hit.i;
      render();
    }
  });
  svg.addEventListener("pointermove", (evt) => {
    if (!drag) return;
    if (drag.type === "pan") {
      const k = drag.box.w / svg.getBoundingClientRect().width;
      setView(
        drag.box.x - (evt.clientX - drag.start[0]) * k,
        drag.box.y - (evt.clientY - drag.start[1]) * k,
        drag.box.w,
        drag.box.h
      );
      return;
    }
    const p = toPage(evt);
    if (drag.type === "draw") {
      const s = state.strokes[selected];
      const q = clampTo(drag.side, p);
      const last = s.points[s.points.length - 1];
      if (Math.hypot(q[0] - last[0], q[1] - last[1]) * pxPerMm() >= 3) {
        s.points.push(q);
        render();
      }
    } else if (drag.type === "point") {
      const s = state.strokes[drag.i];
      s.points[drag.j] = clampTo(s.side, p);
      render();
    }
  });
  function endDrag(evt) {
    if (!drag) return;
    if (drag.type === "draw") {
      const s = state.strokes[selected];
      const q = clampTo(drag.side, toPage(evt));
      const last = s.points[s.points.length - 1];
      if (Math.hypot(q[0] - last[0], q[1] - last[1]) > 1e-6) s.points.push(q);
      if (s.points.length < 2) {
        state.strokes.pop();
        history.pop();
        selected = -1;
      }
    }
    drag = null;
    render();
  }
  svg.addEventListener("pointerup", endDrag);
  svg.addEventListener("pointercancel", endDrag);
  svg.addEventListener(
    "wheel",
    (evt) => {
      evt.preventDefault();
      const p = toPage(evt);
      const b = svg.viewBox.baseVal;
      const k = Math.exp(evt.deltaY * 0.0015);
      setView(p[0] - (p[0] - b.x) * k, p[1] - (p[1] - b.y) * k, b.width * k, b.height * k);
    },
    { passive: false }
  );

  // -- commands ----------------------------------------------------------------
  function setMode(m) {
    mode = m;
    document.querySelectorAll("button.mode").forEach((b) => b.classList.toggle("active", b.dataset.mode === m));
    svg.classList.toggle("move", m !== "draw");
    render();
  }
  function mirror() {
    const s = state.strokes[selected];
    if (!s) return say("select a stroke to mirror (Move mode)", "error");
    snapshot();
    const c = x0(s.side);
    const m = { ...s, name: mirrorName(s.name), points: s.points.map((p) => [2 * c - p[0], p[1]]) };
    state.strokes.push(m);
    selected = state.strokes.length - 1;
    render();
  }
  function deleteStroke() {
    if (selected < 0) return say("select a stroke to delete (Move mode)", "error");
    snapshot();
    state.strokes.splice(selected, 1);
    selected = -1;
    render();
  }
  function setSide(side) {
    const s = state.strokes[selected];
    if (!s || s.side === side) return;
    snapshot();
    // keep world X: page x = x0 + 10 X on the front, x0 - 10 X on the back
    const a = x0(s.side);
    const b = x0(side);
    s.points = s.points.map((p) => [b - (p[0] - a), p[1]]);
    s.side = side;
    render();
  }
  function settings() {
    return {
      fabric: $("set-fabric").value,
      iterations: $("set-iterations").value,
      wrap: $("set-wrap").value,
      offset: $("set-offset").value,
      edgeLength: $("set-edgeLength").value,
    };
  }
  async function post(url, body) {
    const r = await fetch(url, {
      method: "POST",
      headers: { "Content-Type": "application/json", "X-Usdgarment-Token": TOKEN },
      body: JSON.stringify(body || {}),
    });
    return { ok: r.ok, data: await r.json() };
  }
  async function save() {
    const body = { name: $("sketch-name").value, settings: settings(), strokes: state.strokes };
    const r = await post("/api/save", body);
    if (r.ok) {
      errors = [];
      say(`saved ${r.data.strokes} strokes into ${r.data.saved}`, "ok");
    } else {
      errors = r.data.stroke ? [{ stroke: r.data.stroke, message: r.data.error }] : [];
      say(r.data.message || r.data.error, "error");
    }
    render();
    return r.ok;
  }
  async function processSketch() {
    if (!(await save())) return;
    $("process").disabled = true;
    $("result").hidden = true;
    const r = await post("/api/process", {});
    show(r.data);
    polling = setInterval(poll, 1000);
  }
  async function poll() {
    const r = await fetch("/api/process");
    show(await r.json());
  }
  function show(st) {
    $("log").textContent = (st.log || []).join("\n");
    $("log").scrollTop = 1e9;
    if (st.state === "running") return say("process: running...");
    if (polling) clearInterval(polling);
    polling = null;
    $("process").disabled = false;
    if (st.state === "failed") {
      const e = st.error || {};
      errors = e.stroke ? [{ stroke: e.stroke, message: e.message }] : [];
      say(`process failed (exit ${st.exit}): ${e.message || ""}`, "error");
      render();
    } else if (st.state === "done") {
      errors = [];
      say(`process done (exit ${st.exit}): ${st.outdir}`, "ok");
      showResult(st);
      render();
    }
  }
  function showResult(st) {
    const t = Date.now();
    $("previews").replaceChildren(
      ...st.previews.map((p) => Object.assign(document.createElement("img"), { src: `/out/${p}?t=${t}`, alt: p }))
    );
    const rows = st.table.map((p) => {
      const tr = document.createElement("tr");
      const cells = [p.name, p.faces, p.stretch_before.toFixed(6), p.shear_before.toExponential(3),
        p.stretch_after.toFixed(6), p.shear_after.toExponential(3)];
      for (const c of cells) tr.appendChild(Object.assign(document.createElement("td"), { textContent: c }));
      return tr;
    });
    $("table1").querySelector("tbody").replaceChildren(...rows);
    $("patterns").replaceChildren(
      ...st.patterns.map((p) => Object.assign(document.createElement("img"), { src: `/out/${p}?t=${t}`, alt: p, title: p }))
    );
    $("result").hidden = false;
  }

  // -- wiring ------------------------------------------------------------------
  document.querySelectorAll("button.mode").forEach((b) => b.addEventListener("click", () => setMode(b.dataset.mode)));
  $("mirror").addEventListener("click", mirror);
  $("delete-stroke").addEventListener("click", deleteStroke);
  $("undo").addEventListener("click", undo);
  $("fit").addEventListener("click", fit);
  $("save").addEventListener("click", save);
  $("process").addEventListener("click", processSketch);
  document.querySelectorAll('input[name="kind"]').forEach((r) =>
    r.addEventListener("change", () => {
      const s = state.strokes[selected];
      if (s && mode !== "draw") {
        snapshot();
        s.kind = r.value;
        render();
      }
    })
  );
  $("stroke-kind").addEventListener("change", (e) => {
    const s = state.strokes[selected];
    if (!s) return;
    snapshot();
    s.kind = e.target.value;
    render();
  });
  $("stroke-side").addEventListener("change", (e) => setSide(e.target.value));
  $("stroke-pin").addEventListener("change", (e) => {
    const s = state.strokes[selected];
    if (!s) return;
    snapshot();
    s.pin = e.target.checked;
  });
  $("stroke-name").addEventListener("change", (e) => {
    const s = state.strokes[selected];
    if (!s) return;
    snapshot();
    s.name = e.target.value.replace(/[^A-Za-z0-9_]/g, "_") || s.name;
    render();
  });
  document.addEventListener("keydown", (evt) => {
    if (evt.target.tagName === "INPUT" || evt.target.tagName === "SELECT") return;
    if ((evt.ctrlKey || evt.metaKey) && evt.key === "z") {
      evt.preventDefault();
      undo();
    } else if (evt.key === "Delete" || evt.key === "Backspace") deleteStroke();
    else if (evt.key === "d") setMode("draw");
    else if (evt.key === "m") setMode("move");
    else if (evt.key === "x") setMode("delete");
  });
  window.addEventListener("resize", render);

  async function load() {
    const r = await fetch("/api/sketch");
    const data = await r.json();
    state.sheet = data.sheet;
    state.name = data.name;
    state.strokes = data.strokes;
    const img = $("template");
    img.setAttribute("width", data.sheet.width);
    img.setAttribute("height", data.sheet.height);
    $("sketch-name").value = data.name;
    for (const k of ["fabric", "iterations", "wrap", "offset", "edgeLength"]) $(`set-${k}`).value = data.settings[k];
    fit();
    say(`editing ${data.stage}`);
    document.body.dataset.ready = "1";
  }

  // for scripted use (the browser tests drive the page through these)
  window.usdgarmentEditor = { state, pageToClient, setView, fit, setMode, save, processSketch,
    selected: () => selected, errors: () => errors };
  load();
})();
