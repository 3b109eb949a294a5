// The control station's page: one WebSocket for the stream (JSON for measurements and
// statistics, binary messages for the pictures), fetch() for the matcher panel. No library,
// no build step: the robot may have no internet.
"use strict";

(function () {
  const token = new URLSearchParams(window.location.search).get("token");
  const $ = (sel, root) => (root || document).querySelector(sel);
  const fmt = (v, digits) => (v === null || v === undefined || Number.isNaN(v) ? "–" : Number(v).toFixed(digits));
  const state = { matcher: null, parameters: [], urls: {}, lastFrame: null, socket: null, retries: 0 };

  // The token, when the page was opened with one, goes with every request (the cookie the
  // server set also carries it; this covers browsers that refuse cookies).
  function withToken(path) {
    if (!token) return path;
    return path + (path.includes("?") ? "&" : "?") + "token=" + encodeURIComponent(token);
  }
  function headers(extra) {
    const h = Object.assign({}, extra || {});
    if (token) h["Authorization"] = "Bearer " + token;
    return h;
  }

  function text(el, value) { if (el) el.textContent = value; }
  const esc = (v) => String(v).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]);

  // --- statistics and alerts ------------------------------------------------------------

  function showStats(s) {
    text($("#fps"), fmt(s.fps, 1));
    text($("#latency"), fmt(s.latency_ms_median, 0));
    text($("#latency95"), fmt(s.latency_ms_p95, 0));
    text($("#dropped"), s.frames_dropped ?? "–");
    text($("#frames-in"), s.frames_in ?? "–");
    const problems = [];
    if (s.error) problems.push(s.error);
    if (s.render_error) problems.push(s.render_error);
    if (s.source_alive === false && !s.error) problems.push("the source has stopped delivering frames");
    setAlert(problems.join(" · "));
    const rows = Object.entries(s.stage_ms || {}).map(([k, v]) => `<tr><td>${esc(k)}</td><td>${fmt(v, 1)}</td></tr>`);
    $("#timings tbody").innerHTML = rows.join("");
  }

  function setAlert(message) {
    const el = $("#alert");
    el.hidden = !message;
    text(el, message || "");
  }

  function setConnection(kind, message) {
    const el = $("#connection");
    el.className = kind;
    text(el, message);
  }

  // --- views ----------------------------------------------------------------------------

  function ticks(bar) {
    const lo = bar.lo, hi = bar.hi;
    const values = [0, 0.25, 0.5, 0.75, 1].map((f) => lo + f * (hi - lo));
    const digits = hi - lo >= 10 ? 0 : 1;
    return values.map((v, k) => `<span>${v.toFixed(digits)}${k === 4 ? " " + esc(bar.unit) : ""}</span>`).join("");
  }

  function cellTable(rows, far) {
    const body = rows.map((r) => "<tr>" + r.map((v) => {
      const near = v !== null && v < far;
      return `<td class="${near ? "near" : ""}">${v === null ? "–" : v.toFixed(2)}</td>`;
    }).join("") + "</tr>").join("");
    return `<table title="nearest edge per cell, metres">${body}</table>`;
  }

  const describe = {
    left: (m) => `${m.size_px[0]} × ${m.size_px[1]} px`,
    disparity: (m) => {
      const p = m.matcher_params || {};
      const used = ["numDisparities", "blockSize"].filter((k) => k in p).map((k) => `${k} ${p[k]}`).join(", ");
      return `valid ${fmt(100 * m.valid_fraction, 0)} % of pixels · median ${fmt(m.median_px, 2)} px<br>` +
        `<span class="muted">by ${esc(m.matcher || "?")}${used ? " (" + esc(used) + ")" : ""}</span>`;
    },
    depth: (m) => `nearest ${fmt(m.nearest_m, 2)} m · median ${fmt(m.median_m, 2)} m`,
    ged: (m) => `${m.cells[0]} × ${m.cells[1]} cells · nearest ${fmt(m.nearest_m, 2)} m (far = ${fmt(m.far_m, 1)} m)` + cellTable(m.min_depth_m, m.far_m),
    occupancy: (m) => {
      const p = m.pose;
      const robot = p ? `robot at (${fmt(p.x_m, 2)}, ${fmt(p.y_m, 2)}) m, heading ${fmt(p.heading_deg, 0)}°` : "robot pose unknown";
      return `cell ${fmt(100 * m.resolution_m, 1)} cm · ${m.cells[0]} × ${m.cells[1]} cells · ${m.occupied_cells} occupied<br>${robot} · scale bar ${m.scale_bar_m} m`;
    },
    objects: (m) => m.objects.length
      ? "<ol>" + m.objects.map((o) => `<li>${fmt(o.distance_m, 3)} ± ${fmt(o.sigma_m, 3)} m · ${fmt(o.width_m, 2)} × ${fmt(o.height_m, 2)} m</li>`).join("") + "</ol>"
      : `no object measured${m.reason ? ": " + esc(m.reason) : ""}`,
    gap: (m) => m.found
      ? `gap width <b>${fmt(m.width_m, 3)} m</b> · near edge ${fmt(m.near_range_m, 2)} m · far side ${fmt(m.far_range_m, 2)} m`
      : `no gap measured: ${esc(m.reason)}`,
    terrain: (m) => `${fmt(m.area_m2, 2)} m² of ground seen so far · map ${fmt(2 * m.half_extent_m, 0)} × ${fmt(2 * m.half_extent_m, 0)} m around the start`,
  };

  function showFrame(header) {
    state.lastFrame = header;
    text($("#frame-index"), header.index);
    for (const [name, m] of Object.entries(header.views)) {
      const fig = $("#view-" + name);
      if (!fig) continue;
      fig.classList.toggle("off", !m.available);
      if (!m.available) {
        const img = $(".frame img", fig);
        if (img.hasAttribute("src")) img.removeAttribute("src");
        text($(".placeholder", fig), m.reason);
        $(".info", fig).innerHTML = "";
        continue;
      }
      fig.dataset.frame = header.index;
      if (m.bar) {
        const bar = $(".colorbar", fig);
        bar.hidden = false;
        $(".ticks", bar).innerHTML = ticks(m.bar);
      }
      if (name === "disparity") {
        fig.dataset.validFraction = m.valid_fraction;
        fig.dataset.matcherParams = JSON.stringify(m.matcher_params || {});
      }
      $(".info", fig).innerHTML = describe[name] ? describe[name](m) : "";
    }
  }

  function showImage(buffer) {
    const bytes = new Uint8Array(buffer);
    const n = bytes[0];
    const name = String.fromCharCode.apply(null, bytes.subarray(1, 1 + n));
    const fig = $("#view-" + name);
    if (!fig) return;
    const blob = new Blob([bytes.subarray(1 + n)], { type: name === "occupancy" || name === "terrain" ? "image/png" : "image/jpeg" });
    const url = URL.createObjectURL(blob);
    const img = $(".frame img", fig);
    const old = state.urls[name];
    img.onload = () => { if (old) URL.revokeObjectURL(old); fig.dataset.loaded = (Number(fig.dataset.loaded) || 0) + 1; };
    img.src = url;
    state.urls[name] = url;
  }

  // --- the stream -----------------------------------------------------------------------

  function connect() {
    const scheme = window.location.protocol === "https:" ? "wss://" : "ws://";
    const ws = new WebSocket(withToken(scheme + window.location.host + "/ws"));
    ws.binaryType = "arraybuffer";
    state.socket = ws;
    ws.onopen = () => { state.retries = 0; setConnection("ok", "connected"); };
    ws.onmessage = (event) => {
      if (typeof event.data !== "string") { showImage(event.data); return; }
      const msg = JSON.parse(event.data);
      if (msg.type === "stats") showStats(msg);
      else if (msg.type === "frame") showFrame(msg);
    };
    ws.onclose = (event) => {
      const why = event.code === 1008 ? "refused (token?)" : event.code === 1013 ? "too many viewers" : "connection lost";
      setConnection("lost", why + ", retrying…");
      state.retries += 1;
      setTimeout(connect, Math.min(10000, 1000 * state.retries));
    };
  }

  // --- matcher panel --------------------------------------------------------------------

  function paramInput(p, value) {
    const row = document.createElement("label");
    row.className = "param";
    row.textContent = p.name;
    const input = document.createElement("input");
    input.name = p.name;
    input.dataset.type = p.type || "";
    if (p.type === "bool") {
      input.type = "checkbox";
      input.checked = Boolean(value);
    } else {
      input.type = "number";
      if (p.min !== null && p.min !== undefined) input.min = p.min;
      if (p.max !== null && p.max !== undefined) input.max = p.max;
      input.step = p.step !== null && p.step !== undefined ? p.step : p.type === "int" ? 1 : "any";
      input.value = value === null || value === undefined ? "" : value;
    }
    input.title = `${p.name}: ${p.type}` + (p.min !== null && p.min !== undefined ? `, ${p.min} … ${p.max ?? "∞"}` : "") + (p.step ? `, step ${p.step}` : "");
    row.appendChild(input);
    return row;
  }

  function showMatcher(matcher) {
    state.matcher = matcher;
    const select = $("#matcher-name");
    select.innerHTML = matcher.choices.map((c) => `<option value="${esc(c)}">${esc(c)}</option>`).join("");
    select.value = matcher.name;
    showParameters(matcher.parameters, matcher.params);
  }

  function showParameters(parameters, values) {
    state.parameters = parameters;
    const box = $("#matcher-params");
    box.innerHTML = "";
    for (const p of parameters) box.appendChild(paramInput(p, p.name in values ? values[p.name] : p.default));
  }

  function readParameters() {
    const out = {};
    for (const input of document.querySelectorAll("#matcher-params input")) {
      if (input.type === "checkbox") { out[input.name] = input.checked; continue; }
      const raw = input.value.trim();
      const number = Number(raw);
      // Anything that is not a number goes as typed: the server names what is wrong with it.
      out[input.name] = raw !== "" && Number.isFinite(number) ? number : raw;
    }
    return out;
  }

  function message(kind, textValue) {
    const el = $("#matcher-message");
    el.className = kind;
    text(el, textValue);
  }

  async function applyMatcher(event) {
    event.preventDefault();
    const body = JSON.stringify({ name: $("#matcher-name").value, params: readParameters() });
    try {
      const reply = await fetch(withToken("/api/matcher"), { method: "POST", body, headers: headers({ "Content-Type": "application/json" }) });
      const data = await reply.json();
      if (!reply.ok) {
        // The server checked the values and changed nothing; mark the parameter it names.
        let note = "";
        for (const input of document.querySelectorAll("#matcher-params input")) {
          const named = (data.error || "").startsWith(input.name + " ");
          input.classList.toggle("invalid", named);
          if (named && data.matcher && input.name in data.matcher.params) {
            note = ` — nothing changed: ${input.name} is still ${data.matcher.params[input.name]}`;
          }
        }
        message("error", (data.error || `refused (${reply.status})`) + (note || " — nothing changed"));
        return;
      }
      showMatcher(data.matcher);
      message("ok", `applied ${data.matcher.name}`);
    } catch (err) {
      message("error", "cannot reach the station: " + err);
    }
  }

  async function changeMatcher() {
    const name = $("#matcher-name").value;
    const reply = await fetch(withToken(`/api/matcher/${encodeURIComponent(name)}/parameters`), { headers: headers() });
    const data = await reply.json();
    if (!reply.ok) { message("error", data.error); return; }
    const current = state.matcher && state.matcher.name === name ? state.matcher.params : {};
    showParameters(data.parameters, current);
    message("", `${name}: set its parameters, then Apply`);
  }

  async function start() {
    for (const a of document.querySelectorAll("a.button")) a.href = withToken(a.getAttribute("href"));
    $("#matcher-form").addEventListener("submit", applyMatcher);
    $("#matcher-name").addEventListener("change", changeMatcher);
    try {
      const reply = await fetch(withToken("/api/state"), { headers: headers() });
      const s = await reply.json();
      if (!reply.ok) { setAlert(s.error); return; }
      showMatcher(s.matcher);
      const r = s.rig;
      text($("#rig"), `rig: ${r.width} × ${r.height} px, focal ${fmt(r.focal_px, 1)} px, baseline ${fmt(100 * r.baseline, 1)} cm · steps: ${s.steps.join(", ")}`);
    } catch (err) {
      setAlert("cannot reach the station: " + err);
    }
    connect();
  }

  document.addEventListener("DOMContentLoaded", start);
})();
