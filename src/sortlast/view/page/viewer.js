// The page of `sortlast view`: sends the camera, transfer function and settings to the server
// over one WebSocket and draws the frames it answers with. Protocol: docs/viewer.md.
"use strict";

(() => {
  const $ = (id) => document.getElementById(id);
  const token = new URLSearchParams(location.search).get("token") || "";
  const REST_MS = 150;           // the pointer at rest this long: ask for a full frame
  const PLOT_SECONDS = 10;

  // What the tests read (tests/view/test_view_browser.py).
  const probe = { frames: 0, lastFrame: null, sent: [], messages: [], errors: [], connects: 0, closes: [], drawn: [],
                  releasedAt: null };
  window.sortlastView = probe;

  let hello = null;
  let ws = null;
  let camera = { azimuth: 0, elevation: 0, zoom: 1, perspective: false };
  let transfer = [];             // [[value, r, g, b, opacity], ...], increasing values
  let nextId = 1;
  const inputTimes = new Map();  // request id -> performance.now() of the input that caused it
  let pendingInput = null;       // the time of the first input not yet sent
  let restTimer = 0;
  let renderQueued = false;
  let frameHeader = null;        // the header whose image is the next binary message
  let lastFull = null;           // {blob, key}: the last full frame, for "save PNG"
  let saveRequested = false;
  const previewScales = new Map();  // request id -> the scale a preview was asked at
  const requestKeys = new Map();  // request id -> what it asked for (camera, size, quality)
  let drawnId = 0;
  const history = [];            // {t, latency, render, bytes}
  let selected = -1;             // the selected transfer point
  let range = [];                // the range setting: [] (the data's) or [lo, hi]
  let gradient = [];             // the gradient opacity: [[magnitude, factor], ...], [] for off
  let gradientSelected = -1;
  let clipBox = [];              // the clip box: [] or [x0, x1, y0, y1, z0, z1]
  let step = 0;                  // the index of the series' step shown
  let playing = false;
  let playWaitsFor = 0;          // while playing: the id of the frame the next step waits for

  // ---- the connection ----------------------------------------------------------------------
  function connect() {
    ws = new WebSocket(`ws://${location.host}/ws?token=${encodeURIComponent(token)}`);
    ws.binaryType = "blob";
    ws.onopen = () => { probe.connects++; setStatus("connected", true); };
    ws.onmessage = (event) => (typeof event.data === "string" ? onText(event.data) : onImage(event.data));
    ws.onclose = (event) => {
      probe.closes.push(event.code);
      frameHeader = null;
      if (event.code === 4001) {
        setStatus("another page took over this view; reload to take it back", false);
        return;
      }
      setStatus("disconnected; reconnecting…", false);
      setTimeout(connect, 1000);
    };
  }

  function send(message) {
    if (!ws || ws.readyState !== WebSocket.OPEN) return false;
    ws.send(JSON.stringify(message));
    probe.sent.push(message.type);
    if (message.type !== "render" && message.type !== "latency") {
      probe.messages.push(message);
      if (probe.messages.length > 200) probe.messages.shift();
    }
    return true;
  }

  function onText(text) {
    const m = JSON.parse(text);
    if (m.type === "hello") return onHello(m);
    if (m.type === "frame") { frameHeader = m; return; }
    if (m.type === "error") {
      probe.errors.push(m.message);
      showError(m.message);
    }
  }

  // The settings with controls of their own elsewhere on the page (Rendering, Volume, Gradient
  // opacity), which the Settings panel leaves out. clip_planes stays a field there.
  const OWN_CONTROLS = new Set(["method", "threads", "legend", "range", "clip_box", "gradient_opacity"]);

  // One control per setting of the hello's table that has none of its own: a menu for words, a
  // box for flags, a field for numbers and lists. A change sends {"type": "settings", name: value}
  // and asks for a frame; a refusal comes back as an error.
  function fillSettings(rows) {
    const box = $("settings");
    box.textContent = "";
    for (const row of rows || []) {
      if (OWN_CONTROLS.has(row.name)) continue;
      const label = document.createElement("label");
      label.title = row.help;
      label.append(`${row.name.replaceAll("_", " ")} `);
      let input;
      if (row.type === "word" && row.choices.length) {
        input = document.createElement("select");
        for (const c of row.choices) input.add(new Option(c, c));
        input.value = row.value;
      } else if (row.type === "flag") {
        input = document.createElement("input");
        input.type = "checkbox";
        input.checked = row.value;
      } else {
        input = document.createElement("input");
        input.type = row.type === "integer" || row.type === "number" ? "number" : "text";
        if (row.type === "number") input.step = "any";
        input.value = Array.isArray(row.value) ? row.value.join(",") : String(row.value);
      }
      input.id = `setting-${row.name}`;
      input.addEventListener("change", (e) => {
        const value = settingValue(row, e.target);
        if (value === undefined) return showError(`${row.name}: not a ${row.type} value`);
        send({ type: "settings", [row.name]: value });
        requestFrame("full", e.timeStamp);
      });
      label.append(input);
      box.append(label);
    }
  }

  // The JSON value of a settings control, typed as its row says (undefined when it is not one).
  function settingValue(row, input) {
    if (row.type === "flag") return input.checked;
    if (row.type === "word") return input.value;
    if (row.type === "integer" || row.type === "number") {
      const n = Number(input.value);
      return input.value.trim() !== "" && Number.isFinite(n) ? n : undefined;
    }
    const items = input.value.split(",").map((v) => v.trim()).filter((v) => v !== "").map(Number);
    return items.every(Number.isFinite) ? items : undefined;
  }

  // The value of setting `name` in the hello's table (undefined when it has no such row).
  function helloSetting(name) {
    const row = hello && (hello.settings || []).find((r) => r.name === name);
    return row ? row.value : undefined;
  }

  function onHello(m) {
    hello = m;
    $("volume").textContent = `${m.volume} · ${m.ranks} rank${m.ranks === 1 ? "" : "s"}`;
    fillSelect($("method"), m.methods, m.method);
    fillSettings(m.settings);
    range = (helloSetting("range") || []).slice();
    clipBox = (helloSetting("clip_box") || []).slice();
    const g = helloSetting("gradient_opacity") || [];
    gradient = Array.from({ length: g.length / 2 }, (_, i) => [g[2 * i], g[2 * i + 1]]);
    gradientSelected = -1;
    $("setting-legend").checked = Boolean(helloSetting("legend"));
    showRange();
    fillClipBox();
    fillGradientAxis();
    fillSeries();
    $("threads").max = m.max_threads;
    $("threads").value = m.threads;
    // The command's --size, when it is one of the page's choices and this is the first hello.
    const start = String(m.size[0]);
    if (probe.connects <= 1 && m.size[0] === m.size[1] && [...$("size").options].some((o) => o.value === start))
      $("size").value = start;
    const preset = $("preset");
    preset.length = 1;
    for (const p of m.presets) preset.add(new Option(p.name, p.name));
    if (m.transfer.preset) {
      preset.value = m.transfer.preset;
      transfer = presetPoints(m.transfer.preset);
    } else {
      preset.value = "";
      transfer = m.transfer.points.map((p) => p.slice());
    }
    if (!fromHash()) camera = Object.assign({}, m.camera);
    $("perspective").checked = camera.perspective;
    drawTransfer();
    drawGradient();
    requestFrame("full", performance.now());
  }

  async function onImage(blob) {
    const header = frameHeader;
    frameHeader = null;
    if (!header) return;
    const bitmap = await createImageBitmap(blob);
    if (header.id < drawnId) { bitmap.close(); return; }  // a newer frame was decoded first
    drawnId = header.id;
    const view = $("view");
    const ctx = view.getContext("2d");
    ctx.imageSmoothingEnabled = true;
    ctx.drawImage(bitmap, 0, 0, view.width, view.height);
    bitmap.close();
    const now = performance.now();
    probe.frames++;
    probe.lastFrame = { id: header.id, format: header.format, width: header.width, height: header.height };
    if (header.format === "png") {
      lastFull = { blob, key: requestKeys.get(header.id) };
      if (saveRequested) { saveRequested = false; download(blob); }
    }
    let latency = null;
    if (inputTimes.has(header.id)) {
      latency = now - inputTimes.get(header.id);
      for (const id of inputTimes.keys()) if (id <= header.id) inputTimes.delete(id);
      send({ type: "latency", id: header.id, ms: Math.min(latency, 3.6e6) });
    }
    if (header.format === "jpeg" && previewScales.has(header.id))
      adaptPreview(previewScales.get(header.id), header.t_frame * 1000);
    history.push({ t: now, latency, render: header.t_render * 1000, bytes: header.bytes });
    probe.drawn.push({ t: now, latency, format: header.format, render: header.t_render * 1000,
                       composite: header.t_composite * 1000, frame: header.t_frame * 1000, width: header.width });
    if (probe.drawn.length > 1000) probe.drawn.shift();
    while (history.length && history[0].t < now - PLOT_SECONDS * 1000) history.shift();
    showStats(header, latency);
    if (playing && header.id >= playWaitsFor) nextStep();
  }

  // ---- frames ------------------------------------------------------------------------------
  function imageSize() {
    const choice = $("size").value;
    if (choice !== "fit") return [Number(choice), Number(choice)];
    const pane = $("view-pane").getBoundingClientRect();
    const legend = $("legend").style.display === "none" ? 0 : $("legend").offsetWidth + 8;
    const side = Math.max(16, Math.min(4096, Math.floor(Math.min(pane.width - legend, window.innerHeight - 80))));
    return [side, side];
  }

  // Asks for a frame of `quality`; `inputTime` is when the input that caused it happened.
  // Returns the request's id.
  function requestFrame(quality, inputTime) {
    const [w, h] = imageSize();
    const view = $("view");
    if (view.width !== w || view.height !== h) { view.width = w; view.height = h; }
    const id = nextId++;
    const message = { type: "render", id, camera: Object.assign({}, camera), size: [w, h], quality };
    if (quality === "preview") {
      message.scale = previewScale();
      previewScales.set(id, message.scale);
      for (const old of previewScales.keys()) if (old < id - 64) previewScales.delete(old);
    }
    const ok = send(message);
    if (ok && inputTime !== undefined) inputTimes.set(id, inputTime);
    requestKeys.set(id, renderKey(w, h, quality));
    for (const old of requestKeys.keys()) if (old < id - 64) requestKeys.delete(old);
    // The URL follows the view at rest only: replacing it at every preview costs the browser a
    // round trip to its own process each time.
    if (quality === "full") writeHash();
    return id;
  }

  // The previews' resolution over the displayed one: as chosen, or, in "auto", a rung of
  // AUTO_SCALES that keeps the ranks' time per preview (render and composite) near
  // PREVIEW_BUDGET_MS, so that previews come at about 10 a second. Rungs, rather than any
  // scale, keep the ranks' buffers of one size from frame to frame.
  const AUTO_SCALES = [1, 0.75, 0.5, 0.4, 0.33, 0.25];
  const PREVIEW_BUDGET_MS = 70;
  let autoRung = AUTO_SCALES.indexOf(0.5);
  function previewScale() {
    const choice = $("preview").value;
    return choice === "auto" ? AUTO_SCALES[autoRung] : Number(choice);
  }
  // After a preview of `scale` that kept the ranks `ms` milliseconds: one rung finer when the
  // finer one would still fit the budget with room to spare, one coarser when this one did not fit.
  function adaptPreview(scale, ms) {
    if ($("preview").value !== "auto" || scale !== AUTO_SCALES[autoRung]) return;
    if (ms > PREVIEW_BUDGET_MS * 1.15 && autoRung + 1 < AUTO_SCALES.length) {
      autoRung++;
    } else if (autoRung > 0) {
      const finer = AUTO_SCALES[autoRung - 1];
      if (ms * (finer / scale) ** 2 < PREVIEW_BUDGET_MS * 0.85) autoRung--;
    }
  }

  // Input moved the view: a preview at the next animation frame, a full frame once at rest.
  function viewChanged(inputTime) {
    if (pendingInput === null) pendingInput = inputTime;
    if (!renderQueued) {
      renderQueued = true;
      requestAnimationFrame(() => {
        renderQueued = false;
        requestFrame("preview", pendingInput);
        pendingInput = null;
      });
    }
    clearTimeout(restTimer);
    restTimer = setTimeout(() => requestFrame("full", performance.now()), REST_MS);
  }

  // ---- the camera and the URL --------------------------------------------------------------
  function writeHash() {
    const c = camera;
    const hash = `#az=${c.azimuth.toFixed(2)}&el=${c.elevation.toFixed(2)}&zoom=${c.zoom.toFixed(4)}` +
                 `&persp=${c.perspective ? 1 : 0}`;
    if (location.hash !== hash) window.history.replaceState(null, "", location.pathname + location.search + hash);
  }

  // Reads the camera from the URL's hash; false when it names none.
  function fromHash() {
    const h = new URLSearchParams(location.hash.slice(1));
    const az = Number(h.get("az")), el = Number(h.get("el")), zoom = Number(h.get("zoom"));
    if (!h.has("az") || !Number.isFinite(az) || !Number.isFinite(el) || !(zoom > 0 && zoom <= 100)) return false;
    camera = { azimuth: az, elevation: el, zoom, perspective: h.get("persp") === "1" };
    return true;
  }

  function setupCamera() {
    const view = $("view");
    let drag = null;
    view.addEventListener("pointerdown", (e) => {
      drag = { x: e.clientX, y: e.clientY };
      view.setPointerCapture(e.pointerId);
      view.classList.add("dragging");
    });
    view.addEventListener("pointermove", (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      drag = { x: e.clientX, y: e.clientY };
      camera.azimuth = wrapDegrees(camera.azimuth - dx * 0.4);
      camera.elevation = Math.max(-89.9, Math.min(89.9, camera.elevation + dy * 0.4));
      viewChanged(e.timeStamp || performance.now());
    });
    const end = (e) => {
      if (drag) probe.releasedAt = e.timeStamp || performance.now();
      drag = null;
      view.classList.remove("dragging");
    };
    view.addEventListener("pointerup", end);
    view.addEventListener("pointercancel", end);
    view.addEventListener("wheel", (e) => {
      e.preventDefault();
      camera.zoom = Math.max(0.05, Math.min(100, camera.zoom * Math.exp(-e.deltaY * 0.0015)));
      viewChanged(e.timeStamp || performance.now());
    }, { passive: false });
    const reset = () => {
      if (!hello) return;
      camera = Object.assign({}, hello.camera, { perspective: $("perspective").checked });
      requestFrame("full", performance.now());
    };
    view.addEventListener("dblclick", reset);
    $("reset").addEventListener("click", reset);
    $("perspective").addEventListener("change", (e) => {
      camera.perspective = e.target.checked;
      requestFrame("full", e.timeStamp);
    });
    $("size").addEventListener("change", (e) => requestFrame("full", e.timeStamp));
    window.addEventListener("resize", () => { if ($("size").value === "fit") viewChanged(performance.now()); });
    $("method").addEventListener("change", (e) => {
      send({ type: "settings", method: e.target.value });
      requestFrame("full", e.timeStamp);
    });
    $("threads").addEventListener("change", (e) => {
      const max = hello ? hello.max_threads : 1;
      const n = Math.max(1, Math.min(max, Math.round(Number(e.target.value) || 1)));
      e.target.value = n;
      send({ type: "settings", threads: n });
      requestFrame("full", e.timeStamp);
    });
    $("save").addEventListener("click", () => {
      const [w, h] = imageSize();
      if (lastFull && lastFull.key === renderKey(w, h, "full")) return download(lastFull.blob);
      saveRequested = true;
      requestFrame("full", performance.now());
    });
    $("link").addEventListener("click", () => {
      writeHash();
      if (navigator.clipboard) navigator.clipboard.writeText(location.href).catch(() => {});
    });
  }

  function renderKey(w, h, quality) { return JSON.stringify([camera, w, h, quality]); }

  function wrapDegrees(a) { return ((a + 180) % 360 + 360) % 360 - 180; }

  function download(blob) {
    const a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    const c = camera;
    a.download = `sortlast-az${c.azimuth.toFixed(0)}-el${c.elevation.toFixed(0)}-zoom${c.zoom.toFixed(2)}.png`;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
  }

  // ---- the transfer function editor ----------------------------------------------------------
  // A preset's points. The hello gives them over the data's range; a normalized preset spans the
  // range setting instead when it is set (the renderer rescales it so), and so do its points here.
  function presetPoints(name) {
    const p = hello.presets.find((q) => q.name === name);
    if (!p) return [];
    const [dlo, dhi] = hello.value_range, [lo, hi] = valueRange();
    if (!p.normalized || (lo === dlo && hi === dhi)) return p.points.map((q) => q.slice());
    return p.points.map((q) => [lo + (q[0] - dlo) / (dhi - dlo || 1) * (hi - lo), ...q.slice(1)]);
  }

  // The values the editor, the legend and a saved preset span: the range setting, else the data's.
  function valueRange() {
    if (range.length === 2) return range;
    return hello ? hello.value_range : [0, 1];
  }

  // Canvas coordinates of a point, and back.
  function toCanvas(p, canvas) {
    const [lo, hi] = valueRange();
    return [(p[0] - lo) / (hi - lo || 1) * canvas.width, (1 - p[4]) * (canvas.height - 8) + 4];
  }
  function fromCanvas(x, y, canvas) {
    const [lo, hi] = valueRange();
    const value = lo + Math.max(0, Math.min(1, x / canvas.width)) * (hi - lo);
    const opacity = Math.max(0, Math.min(1, 1 - (y - 4) / (canvas.height - 8)));
    return [value, opacity];
  }

  function hex(p) {
    const c = (v) => Math.round(v * 255).toString(16).padStart(2, "0");
    return `#${c(p[1])}${c(p[2])}${c(p[3])}`;
  }

  function drawTransfer() {
    const canvas = $("transfer");
    const ctx = canvas.getContext("2d");
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    const bins = hello ? hello.histogram : [];
    if (bins.length) {  // the bins split the data's range, which the axis (valueRange) may not be
      const top = Math.log1p(Math.max(...bins));
      ctx.fillStyle = "#3a4048";
      const [dlo, dhi] = hello.value_range, [lo, hi] = valueRange();
      const x = (v) => (v - lo) / (hi - lo || 1) * canvas.width;
      const binWidth = (dhi - dlo) / bins.length;
      bins.forEach((count, i) => {
        const h = top > 0 ? Math.log1p(count) / top * canvas.height : 0;
        const x0 = x(dlo + i * binWidth), x1 = x(dlo + (i + 1) * binWidth);
        ctx.fillRect(x0, canvas.height - h, Math.max(1, Math.ceil(x1 - x0)), h);
      });
    }
    ctx.strokeStyle = "#e8e8e8";
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    transfer.forEach((p, i) => {
      const [x, y] = toCanvas(p, canvas);
      if (i === 0) { ctx.moveTo(0, y); }
      ctx.lineTo(x, y);
      if (i === transfer.length - 1) ctx.lineTo(canvas.width, y);
    });
    ctx.stroke();
    transfer.forEach((p, i) => {
      const [x, y] = toCanvas(p, canvas);
      ctx.beginPath();
      ctx.arc(x, y, i === selected ? 6 : 4.5, 0, 2 * Math.PI);
      ctx.fillStyle = hex(p);
      ctx.fill();
      ctx.strokeStyle = i === selected ? "#ffcc33" : "#000";
      ctx.stroke();
    });
    const strip = $("colormap");
    const sctx = strip.getContext("2d");
    const gradient = sctx.createLinearGradient(0, 0, strip.width, 0);
    const [lo, hi] = valueRange();
    for (const p of transfer) gradient.addColorStop(Math.max(0, Math.min(1, (p[0] - lo) / (hi - lo || 1))), hex(p));
    sctx.fillStyle = transfer.length ? gradient : "#000";
    sctx.fillRect(0, 0, strip.width, strip.height);
    const info = $("point-info");
    if (selected >= 0 && selected < transfer.length) {
      const p = transfer[selected];
      info.textContent = `value ${p[0].toPrecision(4)}, opacity ${p[4].toFixed(3)}`;
      $("point-color").value = hex(p);
    } else {
      info.textContent = `${transfer.length} points`;
    }
    drawLegend();
  }

  function transferChanged(inputTime) {
    $("preset").value = "";
    send({ type: "transfer", points: transfer });
    drawTransfer();
    viewChanged(inputTime);
  }

  function setupTransfer() {
    const canvas = $("transfer");
    let dragging = -1;
    const hit = (e) => {
      const r = canvas.getBoundingClientRect();
      const x = (e.clientX - r.left) * canvas.width / r.width, y = (e.clientY - r.top) * canvas.height / r.height;
      const i = transfer.findIndex((p) => {
        const [px, py] = toCanvas(p, canvas);
        return Math.hypot(px - x, py - y) < 8;
      });
      return { i, x, y };
    };
    canvas.addEventListener("pointerdown", (e) => {
      const h = hit(e);
      if (h.i < 0) {  // a new point between its neighbours, coloured as the curve is there
        const [value, opacity] = fromCanvas(h.x, h.y, canvas);
        if (transfer.length >= 256 || transfer.some((p) => p[0] === value)) return;
        const after = transfer.findIndex((p) => p[0] > value);
        const at = after < 0 ? transfer.length : after;
        const near = transfer[Math.min(at, transfer.length - 1)] || [0, 1, 1, 1, 0];
        transfer.splice(at, 0, [value, near[1], near[2], near[3], opacity]);
        h.i = at;
        transferChanged(e.timeStamp);
      }
      selected = dragging = h.i;
      canvas.setPointerCapture(e.pointerId);
      drawTransfer();
    });
    canvas.addEventListener("pointermove", (e) => {
      if (dragging < 0) return;
      const h = hit(e);
      let [value, opacity] = fromCanvas(h.x, h.y, canvas);
      const [lo, hi] = valueRange();
      const gap = (hi - lo) * 1e-4 || 1e-6;
      const below = dragging > 0 ? transfer[dragging - 1][0] + gap : -Infinity;
      const above = dragging < transfer.length - 1 ? transfer[dragging + 1][0] - gap : Infinity;
      value = Math.max(below, Math.min(above, value));
      transfer[dragging][0] = value;
      transfer[dragging][4] = opacity;
      transferChanged(e.timeStamp);
    });
    const end = () => { dragging = -1; };
    canvas.addEventListener("pointerup", end);
    canvas.addEventListener("pointercancel", end);
    const remove = (e) => {
      if (selected < 0 || transfer.length <= 1) return;
      transfer.splice(selected, 1);
      selected = -1;
      transferChanged(e.timeStamp);
    };
    canvas.addEventListener("dblclick", (e) => { if (hit(e).i >= 0) remove(e); });
    $("remove-point").addEventListener("click", remove);
    $("point-color").addEventListener("input", (e) => {
      if (selected < 0) return;
      const v = e.target.value;
      const p = transfer[selected];
      [p[1], p[2], p[3]] = [1, 3, 5].map((k) => parseInt(v.slice(k, k + 2), 16) / 255);
      transferChanged(e.timeStamp);
    });
    $("preset").addEventListener("change", (e) => {
      if (!e.target.value) return;
      transfer = presetPoints(e.target.value);
      selected = -1;
      send({ type: "transfer", preset: e.target.value });
      drawTransfer();
      requestFrame("full", e.timeStamp);
    });
  }

  // ---- the value range: the range setting ----------------------------------------------------
  // The fields show valueRange(). A new range moves the editor's points with it, as ParaView
  // rescales a colour map to a custom range; a preset chosen by name is rescaled by the renderer
  // when it is normalized, and its points here likewise (presetPoints).
  function showRange() {
    const [lo, hi] = valueRange();
    $("range-lo").value = String(lo);
    $("range-hi").value = String(hi);
    $("range-reset").disabled = range.length !== 2;
  }

  function setRange(next, inputTime) {
    const [oldLo, oldHi] = valueRange();
    range = next;
    const [lo, hi] = valueRange();
    send({ type: "settings", range: next });
    if ($("preset").value) {
      transfer = presetPoints($("preset").value);
    } else if (lo !== oldLo || hi !== oldHi) {
      transfer = transfer.map((p) => [lo + (p[0] - oldLo) / (oldHi - oldLo || 1) * (hi - lo), ...p.slice(1)]);
      send({ type: "transfer", points: transfer });
    }
    showRange();
    drawTransfer();
    requestFrame("full", inputTime);
  }

  function setupRange() {
    const changed = (e) => {
      const lo = Number($("range-lo").value), hi = Number($("range-hi").value);
      if ($("range-lo").value.trim() === "" || $("range-hi").value.trim() === "" || !Number.isFinite(lo) ||
          !Number.isFinite(hi) || !(lo < hi)) {
        showRange();
        return showError("value range: two numbers lo < hi");
      }
      setRange([lo, hi], e.timeStamp);
    };
    $("range-lo").addEventListener("change", changed);
    $("range-hi").addEventListener("change", changed);
    $("range-reset").addEventListener("click", (e) => setRange([], e.timeStamp));
  }

  // ---- the clip box: two sliders per axis over the volume's bounds ---------------------------
  const AXES = ["x", "y", "z"];

  // The box the sliders stand for: the clip box, or the bounds when there is none.
  function clipOrBounds() { return clipBox.length === 6 ? clipBox : (hello ? hello.bounds : [0, 1, 0, 1, 0, 1]); }

  function fillClipBox() {
    const box = $("clip-box");
    box.textContent = "";
    const bounds = hello.bounds, now = clipOrBounds();
    AXES.forEach((axis, a) => {
      const row = document.createElement("div");
      row.className = "clip-row";
      const name = document.createElement("span");
      name.className = "axis";
      name.textContent = axis;
      row.append(name);
      for (const end of [0, 1]) {
        const slider = document.createElement("input");
        slider.type = "range";
        slider.id = `clip-${axis}${end}`;
        slider.min = String(bounds[2 * a]);
        slider.max = String(bounds[2 * a + 1]);
        slider.step = "any";
        slider.value = String(now[2 * a + end]);
        slider.title = `${axis}${end}: the box's ${end ? "upper" : "lower"} ${axis}`;
        slider.addEventListener("input", (e) => clipMoved(a, end, e.timeStamp || performance.now()));
        row.append(slider);
      }
      const values = document.createElement("span");
      values.className = "values";
      values.id = `clip-${axis}-values`;
      row.append(values);
      box.append(row);
    });
    showClipBox();
  }

  // Each axis' kept interval as text, and the reset button's state.
  function showClipBox() {
    const now = clipOrBounds();
    const text = (v) => Number(v.toPrecision(4)).toString();
    AXES.forEach((axis, a) => { $(`clip-${axis}-values`).textContent = `${text(now[2 * a])} – ${text(now[2 * a + 1])}`; });
    $("clip-reset").disabled = clipBox.length !== 6;
  }

  // Slider `end` (0 lower, 1 upper) of axis `a` moved: the box with it (the other end pushed
  // along so that lower <= upper), sent whole; previews while it moves, a full frame at rest.
  function clipMoved(a, end, inputTime) {
    const next = clipOrBounds().slice();
    AXES.forEach((axis, k) => { for (const e of [0, 1]) next[2 * k + e] = Number($(`clip-${axis}${e}`).value); });
    if (next[2 * a] > next[2 * a + 1]) {
      next[2 * a + 1 - end] = next[2 * a + end];
      $(`clip-${AXES[a]}${1 - end}`).value = String(next[2 * a + end]);
    }
    clipBox = next;
    send({ type: "settings", clip_box: clipBox });
    showClipBox();
    viewChanged(inputTime);
  }

  function setupClipBox() {
    $("clip-reset").addEventListener("click", (e) => {
      clipBox = [];
      send({ type: "settings", clip_box: [] });
      fillClipBox();
      requestFrame("full", e.timeStamp);
    });
  }

  // ---- the gradient opacity editor -----------------------------------------------------------
  // Points (gradient magnitude, opacity factor 0..1) over 0..the axis' end, linear in between and
  // constant beyond, as the renderer applies them. No point: off (a factor of 1 everywhere).

  // The axis' end: hello.gradient_max (the steepest a voxel step can be) or a fraction of it.
  function gradientEnd() { return (hello ? hello.gradient_max : 1) * Number($("gradient-axis").value || 1); }

  function fillGradientAxis() {
    const select = $("gradient-axis");
    const kept = select.value;
    select.length = 0;
    for (const f of [1, 0.25, 0.0625]) select.add(new Option(Number((hello.gradient_max * f).toPrecision(3)).toString(), String(f)));
    select.value = [...select.options].some((o) => o.value === kept) ? kept : "1";
  }

  function gradientToCanvas(p, canvas) {
    return [p[0] / gradientEnd() * canvas.width, (1 - p[1]) * (canvas.height - 20) + 4];
  }
  function gradientFromCanvas(x, y, canvas) {
    const g = Math.max(0, Math.min(1, x / canvas.width)) * gradientEnd();
    const factor = Math.max(0, Math.min(1, 1 - (y - 4) / (canvas.height - 20)));
    return [g, factor];
  }

  function drawGradient() {
    const canvas = $("gradient");
    const ctx = canvas.getContext("2d");
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    const bottom = canvas.height - 16;
    ctx.fillStyle = "#80868b";
    ctx.font = "11px system-ui, sans-serif";
    ctx.textBaseline = "alphabetic";
    const end = gradientEnd();
    for (const f of [0, 0.25, 0.5, 0.75, 1]) {  // the g axis' numbers, each inside the canvas
      const text = Number((end * f).toPrecision(3)).toString();
      const w = ctx.measureText(text).width;
      const x = Math.max(0, Math.min(canvas.width - w, f * canvas.width - w / 2));
      ctx.fillRect(Math.min(canvas.width - 1, f * canvas.width), bottom, 1, 3);
      ctx.fillText(text, x, canvas.height - 2);
    }
    ctx.fillStyle = "#3a4048";
    ctx.fillRect(0, bottom, canvas.width, 1);
    if (!gradient.length) {
      ctx.strokeStyle = "#80868b";
      ctx.setLineDash([4, 4]);
      ctx.beginPath();
      ctx.moveTo(0, 4.5);
      ctx.lineTo(canvas.width, 4.5);
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.fillStyle = "#80868b";
      ctx.fillText("off: click to add a point", 8, 24);
    } else {
      ctx.strokeStyle = "#e8e8e8";
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      gradient.forEach((p, i) => {
        const [x, y] = gradientToCanvas(p, canvas);
        if (i === 0) ctx.moveTo(0, y);
        ctx.lineTo(x, y);
        if (i === gradient.length - 1) ctx.lineTo(canvas.width, y);
      });
      ctx.stroke();
      ctx.lineWidth = 1;
      gradient.forEach((p, i) => {
        const [x, y] = gradientToCanvas(p, canvas);
        ctx.beginPath();
        ctx.arc(x, y, i === gradientSelected ? 6 : 4.5, 0, 2 * Math.PI);
        ctx.fillStyle = "#d8dadc";
        ctx.fill();
        ctx.strokeStyle = i === gradientSelected ? "#ffcc33" : "#000";
        ctx.stroke();
      });
    }
    const info = $("gradient-info");
    const p = gradient[gradientSelected];
    info.textContent = p ? `|∇| ${Number(p[0].toPrecision(4))}, factor ${p[1].toFixed(3)}`
                         : gradient.length ? `${gradient.length} points` : "";
    $("gradient-off").disabled = !gradient.length;
  }

  // Sends the points as the gradient_opacity setting ([] for off), redraws, asks for frames.
  function gradientChanged(inputTime) {
    send({ type: "settings", gradient_opacity: gradient.flat() });
    drawGradient();
    viewChanged(inputTime);
  }

  function setupGradient() {
    const canvas = $("gradient");
    let dragging = -1;
    const hit = (e) => {
      const r = canvas.getBoundingClientRect();
      const x = (e.clientX - r.left) * canvas.width / r.width, y = (e.clientY - r.top) * canvas.height / r.height;
      const i = gradient.findIndex((p) => {
        const [px, py] = gradientToCanvas(p, canvas);
        return Math.hypot(px - x, py - y) < 8;
      });
      return { i, x, y };
    };
    canvas.addEventListener("pointerdown", (e) => {
      const h = hit(e);
      if (h.i < 0) {  // a new point between its neighbours
        const [g, factor] = gradientFromCanvas(h.x, h.y, canvas);
        if (gradient.length >= 64 || gradient.some((p) => p[0] === g)) return;
        const after = gradient.findIndex((p) => p[0] > g);
        h.i = after < 0 ? gradient.length : after;
        gradient.splice(h.i, 0, [g, factor]);
        gradientSelected = h.i;
        gradientChanged(e.timeStamp);
      }
      gradientSelected = dragging = h.i;
      canvas.setPointerCapture(e.pointerId);
      drawGradient();
    });
    canvas.addEventListener("pointermove", (e) => {
      if (dragging < 0) return;
      const h = hit(e);
      let [g, factor] = gradientFromCanvas(h.x, h.y, canvas);
      const gap = gradientEnd() * 1e-4;
      const below = dragging > 0 ? gradient[dragging - 1][0] + gap : 0;
      const above = dragging < gradient.length - 1 ? gradient[dragging + 1][0] - gap : Infinity;
      g = Math.max(below, Math.min(above, g));
      gradient[dragging] = [g, factor];
      gradientChanged(e.timeStamp);
    });
    const end = () => { dragging = -1; };
    canvas.addEventListener("pointerup", end);
    canvas.addEventListener("pointercancel", end);
    canvas.addEventListener("dblclick", (e) => {
      const i = hit(e).i;
      if (i < 0) return;
      gradient.splice(i, 1);
      gradientSelected = -1;
      gradientChanged(e.timeStamp);
    });
    $("gradient-off").addEventListener("click", (e) => {
      gradient = [];
      gradientSelected = -1;
      gradientChanged(e.timeStamp);
    });
    $("gradient-axis").addEventListener("change", () => drawGradient());
  }

  // ---- the time series: a step slider and play -----------------------------------------------
  // {"type": "step", "index": k} makes the ranks read step k (and start reading k + 1); playing
  // asks for the next step once the frame of the last one is drawn.
  function fillSeries() {
    const steps = hello.steps || [];
    $("series").hidden = steps.length === 0;
    if (!steps.length) return stopPlaying();
    step = Math.max(0, Math.min(steps.length - 1, hello.step || 0));
    $("step").max = String(steps.length - 1);
    $("step").value = String(step);
    showStep();
  }

  function showStep() {
    const steps = hello.steps || [];
    $("step-info").textContent = `step ${steps[step]} (${step + 1} of ${steps.length})`;
  }

  // Shows step `index`: tells the ranks and asks for a full frame, whose id it returns.
  function setStep(index, inputTime) {
    step = index;
    $("step").value = String(step);
    showStep();
    send({ type: "step", index: step });
    return requestFrame("full", inputTime);
  }

  function nextStep() {
    if (step + 1 >= (hello.steps || []).length) return stopPlaying();
    playWaitsFor = setStep(step + 1, performance.now());
  }

  function stopPlaying() {
    playing = false;
    $("play").textContent = "play";
  }

  function setupSeries() {
    $("step").addEventListener("input", (e) => {
      stopPlaying();
      setStep(Number(e.target.value), e.timeStamp);
    });
    $("play").addEventListener("click", () => {
      if (playing) return stopPlaying();
      playing = true;
      $("play").textContent = "pause";
      if (step + 1 >= hello.steps.length) playWaitsFor = setStep(0, performance.now());  // from the start again
      else nextStep();
    });
  }

  // The legend the ranks draw into the frames (the legend setting), beside the page's own.
  function setupLegendSetting() {
    $("setting-legend").addEventListener("change", (e) => {
      send({ type: "settings", legend: e.target.checked });
      requestFrame("full", e.timeStamp);
    });
  }

  // ---- the colour legend beside the image ------------------------------------------------------
  // The same legend `--legend` draws into the frames (src/sortlast/annotate/legend.hpp): the
  // transfer function's colours over the volume's value range, lo at the bottom, with 3 to 5
  // rounded numbers, and left of the bar the opacity profile (opacity over its largest value).

  // `value` in the fewest digits that put it within resolution / 2, fixed or as "1.5e6".
  function formatTick(value, resolution, scientific) {
    if (Math.abs(value) <= resolution / 2) return "0";
    let text = "";
    for (let digits = 0; digits <= 17; digits++) {
      text = scientific ? value.toExponential(digits) : value.toFixed(digits);
      if (Math.abs(Number(text) - value) <= resolution / 2) break;
    }
    return text.replace("e+", "e");
  }

  // [[value, label], ...] from lo up: lo, the multiples of the smallest step of 1, 2, 2.5 or 5
  // times a power of ten that leaves at most 3 inside (none within 0.35 steps of an end), hi.
  function legendTicks(lo, hi) {
    const magnitude = Math.max(Math.abs(lo), Math.abs(hi));
    const scientific = magnitude >= 1e5 || (magnitude > 0 && magnitude < 1e-3);
    if (!(hi > lo)) return [[lo, formatTick(lo, magnitude > 0 ? magnitude * 1e-6 : 1, scientific)]];
    const span = hi - lo;
    if (!Number.isFinite(span)) return [[lo, formatTick(lo, magnitude * 1e-4, true)], [hi, formatTick(hi, magnitude * 1e-4, true)]];
    const decade = Math.pow(10, Math.floor(Math.log10(span)) - 2);
    let inner = [], step = 0;
    search: for (let power = 0; power < 6; power++) {
      for (const mantissa of [1, 2, 2.5, 5]) {
        step = mantissa * decade * Math.pow(10, power);
        inner = [];
        for (let k = Math.ceil((lo + 0.35 * step) / step); k * step < hi - 0.35 * step && inner.length <= 3; k++)
          inner.push(k * step);
        if (inner.length <= 3) break search;
      }
    }
    return [[lo, formatTick(lo, span * 1e-4, scientific)],
            ...inner.map((v) => [v, formatTick(v, step * 1e-3, scientific)]),
            [hi, formatTick(hi, span * 1e-4, scientific)]];
  }

  // The transfer function's [r, g, b, opacity] at `value`: linear between points, constant beyond.
  function transferAt(value) {
    if (!transfer.length) return [1, 1, 1, 0];
    const after = transfer.findIndex((p) => p[0] > value);
    if (after === 0) return transfer[0].slice(1);
    if (after < 0) return transfer[transfer.length - 1].slice(1);
    const a = transfer[after - 1], b = transfer[after];
    const f = (value - a[0]) / (b[0] - a[0]);
    return [1, 2, 3, 4].map((k) => a[k] + (b[k] - a[k]) * f);
  }

  function drawLegend() {
    const canvas = $("legend");
    if (!canvas || canvas.style.display === "none") return;
    const view = $("view");
    const height = Math.round(view.clientHeight || view.height);
    const [lo, hi] = valueRange();
    const ticks = legendTicks(lo, hi);
    const font = 12, cap = Math.round(font * 0.73), pad = 8, stripWidth = 5, stripGap = 3, barWidth = 14;
    const tickLength = 5, labelGap = 4;
    const ratio = window.devicePixelRatio || 1;
    let ctx = canvas.getContext("2d");
    ctx.font = `${font}px "DejaVu Sans", system-ui, sans-serif`;
    const labelWidth = Math.max(...ticks.map(([, label]) => ctx.measureText(label).width));
    const width = Math.ceil(pad + stripWidth + stripGap + 1 + barWidth + 1 + tickLength + labelGap + labelWidth + pad);
    canvas.style.width = `${width}px`;
    canvas.style.height = `${height}px`;
    canvas.width = Math.round(width * ratio);
    canvas.height = Math.round(height * ratio);
    ctx = canvas.getContext("2d");  // resizing reset its state
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    ctx.font = `${font}px "DejaVu Sans", system-ui, sans-serif`;
    ctx.clearRect(0, 0, width, height);
    const barHeight = Math.max(2 * cap + 2, Math.round(height * 0.4));
    const barX = pad + stripWidth + stripGap + 1, barBottom = height - pad - Math.ceil(cap / 2) - 1;
    const barTop = barBottom - barHeight;
    const rowOf = (v) => (hi > lo ? barBottom - 1 - Math.round((v - lo) / (hi - lo) * (barHeight - 1))
                                  : Math.round(barTop + barHeight / 2));
    const maxOpacity = Math.max(0, ...transfer.map((p) => p[4]));
    for (let y = barTop; y < barBottom; y++) {
      const c = transferAt(lo + (barBottom - 1 - y) / Math.max(1, barHeight - 1) * (hi - lo));
      ctx.fillStyle = `rgb(${c.slice(0, 3).map((v) => Math.round(Math.max(0, Math.min(1, v)) * 255)).join(",")})`;
      ctx.fillRect(barX, y, barWidth, 1);
      if (maxOpacity > 0) {
        ctx.fillStyle = "rgba(255,255,255,0.15)";
        ctx.fillRect(pad, y, stripWidth, 1);
        const filled = Math.max(0, c[3]) / maxOpacity * stripWidth;
        ctx.fillStyle = "rgba(255,255,255,0.85)";
        ctx.fillRect(pad + stripWidth - filled, y, filled, 1);
      }
    }
    ctx.strokeStyle = "rgba(255,255,255,0.6)";
    ctx.lineWidth = 1;
    ctx.strokeRect(barX - 0.5, barTop - 0.5, barWidth + 1, barHeight + 1);
    ctx.fillStyle = "#fff";
    ctx.textBaseline = "alphabetic";
    let last = Infinity;
    ticks.forEach(([value, label], i) => {
      const row = rowOf(value);
      const end = i === 0 || i === ticks.length - 1;
      if (!end && (last - row < 1.5 * cap || row - rowOf(hi) < 1.5 * cap)) return;
      last = row;
      ctx.fillRect(barX + barWidth + 1, row, tickLength, 1);
      ctx.fillText(label, barX + barWidth + 1 + tickLength + labelGap, row + cap / 2 + 0.5);
    });
    probe.legendDrawn = { lo, hi, labels: ticks.map(([, label]) => label), bar: [barX, barTop, barWidth, barHeight] };
  }

  function setupLegend() {
    const box = $("show-legend");
    box.addEventListener("change", () => {
      $("legend").style.display = box.checked ? "" : "none";
      drawLegend();
    });
    if (window.ResizeObserver) new ResizeObserver(() => drawLegend()).observe($("view"));
  }
  probe.legendTicks = (lo, hi) => legendTicks(lo, hi).map(([, label]) => label);
  probe.transferAt = (value) => transferAt(value);

  // ---- ParaView presets: the editor's points saved as one, and one loaded into the editor ------
  // Saved: ColorSpace RGB, every midpoint 0.5 and sharpness 0, both curves from the value range's
  // low end to its high end (ParaView rescales each curve from its own ends), so ParaView shows
  // the curves the editor shows.
  function paraviewPreset(name) {
    const [lo, hi] = valueRange();
    const inside = transfer.filter((p) => p[0] > lo && p[0] < hi);
    const ends = [[lo, ...pointAt(lo)], ...inside, [hi, ...pointAt(hi)]];
    return [{ Name: name, ColorSpace: "RGB", RGBPoints: ends.flatMap((p) => [p[0], p[1], p[2], p[3]]),
              Points: ends.flatMap((p) => [p[0], p[4], 0.5, 0]) }];
  }

  // The editor's curves at `value`: [r, g, b, opacity], linear between points, constant beyond.
  function pointAt(value) {
    if (!transfer.length) return [1, 1, 1, 0];
    const after = transfer.findIndex((p) => p[0] >= value);
    if (after === 0) return transfer[0].slice(1);
    if (after < 0) return transfer[transfer.length - 1].slice(1);
    const a = transfer[after - 1], b = transfer[after];
    const f = (value - a[0]) / (b[0] - a[0]);
    return [1, 2, 3, 4].map((k) => a[k] + f * (b[k] - a[k]));
  }

  // A preset file's first preset as editor points over the value range, or a reason it is not
  // one. Colours are interpolated in RGB between the preset's points (the renderer's own import,
  // --transfer file.json, follows ColorSpace exactly); the page says so for other spaces.
  function presetFilePoints(file) {
    const preset = Array.isArray(file) ? file[0] : file;
    if (!preset || !Array.isArray(preset.RGBPoints) || preset.RGBPoints.length < 4 || preset.RGBPoints.length % 4)
      return { error: "not a ParaView preset: no RGBPoints (x, r, g, b, ...)" };
    const quads = (a) => Array.from({ length: a.length / 4 }, (_, i) => a.slice(4 * i, 4 * i + 4).map(Number));
    const rgb = quads(preset.RGBPoints);
    const op = Array.isArray(preset.Points) && preset.Points.length >= 4 && preset.Points.length % 4 === 0
      ? quads(preset.Points) : [[0, 0, 0.5, 0], [1, 1, 0.5, 0]];
    if ([...rgb, ...op].some((q) => q.some((v) => !Number.isFinite(v)) || q.slice(1).some((v) => v < 0 || v > 1)))
      return { error: "ParaView preset: a number that is not finite or not in [0, 1]" };
    const [lo, hi] = valueRange();
    // Each curve rescaled from its own ends to [lo, hi], as ParaView applies a preset.
    const scaled = (q) => {
      const a = q[0][0], b = q[q.length - 1][0];
      return q.map((p) => [b > a ? lo + (p[0] - a) / (b - a) * (hi - lo) : lo, ...p.slice(1)]);
    };
    const colours = scaled(rgb), opacities = scaled(op);
    const at = (curve, v, k) => {
      const i = curve.findIndex((p) => p[0] >= v);
      if (i === 0) return curve[0][k];
      if (i < 0) return curve[curve.length - 1][k];
      const a = curve[i - 1], b = curve[i];
      return b[0] > a[0] ? a[k] + (v - a[0]) / (b[0] - a[0]) * (b[k] - a[k]) : b[k];
    };
    let values = [...new Set([...colours, ...opacities].map((p) => p[0]))].sort((a, b) => a - b);
    if (values.length > 256) values = Array.from({ length: 256 }, (_, i) => values[Math.round(i * (values.length - 1) / 255)]);
    const points = values.map((v) => [v, at(colours, v, 1), at(colours, v, 2), at(colours, v, 3), at(opacities, v, 1)]);
    const space = preset.ColorSpace || "Diverging";
    const note = space === "RGB" ? "" : `${preset.Name || "preset"}: its ${space} colours are shown interpolated in RGB`;
    return { points, note };
  }

  function setupPresetFiles() {
    $("save-preset").addEventListener("click", () => {
      const name = `sortlast ${hello ? hello.volume : "view"}`;
      const blob = new Blob([JSON.stringify(paraviewPreset(name), null, 1)], { type: "application/json" });
      const a = document.createElement("a");
      a.href = URL.createObjectURL(blob);
      a.download = "sortlast-preset.json";
      document.body.appendChild(a);
      a.click();
      a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 10000);
    });
    $("load-preset").addEventListener("change", async (e) => {
      const file = e.target.files[0];
      e.target.value = "";
      if (!file) return;
      let loaded;
      try {
        loaded = presetFilePoints(JSON.parse(await file.text()));
      } catch (err) {
        loaded = { error: `${file.name}: not JSON (${err.message})` };
      }
      if (loaded.error) return showError(loaded.error);
      if (loaded.note) showError(loaded.note);
      transfer = loaded.points;
      selected = -1;
      transferChanged(performance.now());
    });
  }
  probe.paraviewPreset = (name) => paraviewPreset(name);
  probe.loadPresetText = (text) => {
    const loaded = presetFilePoints(JSON.parse(text));
    if (loaded.error) return loaded.error;
    transfer = loaded.points;
    transferChanged(performance.now());
    return transfer.length;
  };

  // ---- statistics ----------------------------------------------------------------------------
  function ms(seconds) { return `${(seconds * 1000).toFixed(1)} ms`; }
  function bytesText(n) { return n >= 1048576 ? `${(n / 1048576).toFixed(2)} MB` : `${(n / 1024).toFixed(1)} kB`; }

  function showStats(header, latency) {
    $("s-render").textContent = ms(header.t_render);
    $("s-composite").textContent = ms(header.t_composite);
    $("s-frame").textContent = ms(header.t_frame);
    $("s-encode").textContent = ms(header.t_encode || 0);
    const now = performance.now();
    const recent = history.filter((h) => h.t > now - 1000);
    $("s-fps").textContent = recent.length.toString();
    const perSecond = recent.reduce((s, h) => s + h.bytes, 0);
    $("s-bytes").textContent = `${bytesText(header.bytes)} · ${bytesText(perSecond)}/s`;
    if (latency !== null) $("s-latency").textContent = `${latency.toFixed(1)} ms`;
    $("s-last").textContent = `#${header.id} ${header.format} ${header.width}×${header.height}`;
    drawPlot();
  }

  function drawPlot() {
    const canvas = $("plot");
    const ctx = canvas.getContext("2d");
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    const now = performance.now();
    const x = (t) => (1 - (now - t) / (PLOT_SECONDS * 1000)) * canvas.width;
    const top = Math.max(50, ...history.map((h) => Math.max(h.latency || 0, h.render)));
    const line = (color, value) => {
      ctx.strokeStyle = color;
      ctx.beginPath();
      let started = false;
      for (const h of history) {
        const v = value(h);
        if (v === null) continue;
        const y = canvas.height - Math.min(1, v / top) * (canvas.height - 4);
        if (started) ctx.lineTo(x(h.t), y); else { ctx.moveTo(x(h.t), y); started = true; }
      }
      ctx.stroke();
    };
    line("#e8a040", (h) => h.latency);
    line("#58a6ff", (h) => h.render);
    line("#6fcf6f", (h) => {  // frames in the second before h, on the same scale as 1 fps = top/60
      const n = history.filter((g) => g.t <= h.t && g.t > h.t - 1000).length;
      return n * top / 60;
    });
    ctx.fillStyle = "#80868b";
    ctx.fillText(`${top.toFixed(0)} ms`, 4, 10);
  }

  // ---- small helpers -------------------------------------------------------------------------
  function fillSelect(select, names, chosen) {
    select.length = 0;
    for (const n of names) select.add(new Option(n, n));
    select.value = chosen;
  }

  function setStatus(text, live) {
    const s = $("status");
    s.textContent = text;
    s.classList.toggle("live", live);
  }

  let errorTimer = 0;
  function showError(message) {
    $("error").textContent = message;
    clearTimeout(errorTimer);
    errorTimer = setTimeout(() => { $("error").textContent = ""; }, 6000);
  }

  // For the browser test: send a raw text or bytes, drop the socket, find a transfer point.
  probe.sendRaw = (data) => ws.send(data);
  probe.dropSocket = () => ws.close();
  probe.transferPointOnPage = (i) => {
    const canvas = $("transfer");
    const r = canvas.getBoundingClientRect();
    const [x, y] = toCanvas(transfer[i], canvas);
    return [r.left + x * r.width / canvas.width, r.top + y * r.height / canvas.height];
  };
  probe.transfer = () => transfer.map((p) => p.slice());
  // The last full frame drawn: its PNG file as base64 and what it was asked for
  // ([camera, width, height, "full"] as JSON), or null before the first.
  probe.lastFullFrame = async () => {
    if (!lastFull) return null;
    const bytes = new Uint8Array(await lastFull.blob.arrayBuffer());
    let text = "";
    for (let i = 0; i < bytes.length; i += 0x8000) text += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
    return { png: btoa(text), key: lastFull.key };
  };

  // For the browser test: set a control's value as a user would and fire its event.
  probe.setControl = (id, value, event) => {
    const input = $(id);
    if (input.type === "checkbox") input.checked = value; else input.value = String(value);
    input.dispatchEvent(new Event(event || "change", { bubbles: true }));
  };
  probe.gradient = () => gradient.map((p) => p.slice());
  probe.gradientPointOnPage = (g, factor) => {
    const canvas = $("gradient");
    const r = canvas.getBoundingClientRect();
    const [x, y] = gradientToCanvas([g, factor], canvas);
    return [r.left + x * r.width / canvas.width, r.top + y * r.height / canvas.height];
  };
  probe.valueRange = () => valueRange().slice();
  probe.hello = () => hello;
  probe.step = () => step;

  setupCamera();
  setupTransfer();
  setupPresetFiles();
  setupLegend();
  setupLegendSetting();
  setupRange();
  setupClipBox();
  setupGradient();
  setupSeries();
  drawTransfer();
  drawGradient();
  connect();
})();
