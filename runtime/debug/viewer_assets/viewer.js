// vlbc replay viewer (inlined into the page by runtime/viewer.py; no network, no libraries).
(() => {
  "use strict";
  const D = JSON.parse(document.getElementById("trace-data").textContent);
  const STATUS_COLOR = { INVALID: "#c3c8d1", RUNNING: "#f0a30a", SUCCESS: "#2e9e5b", FAILURE: "#d63b3b" };
  const ARM_COLOR = { left: "#2f6fd6", right: "#d6572f" };
  const OBJ_COLORS = ["#19d3ff", "#ff4fc3", "#a6ff3f", "#ffd23f", "#b58cff", "#ff8c3f"];
  const STALE_S = 0.45;
  const $ = (id) => document.getElementById(id);
  const nodes = D.nodes;
  const byId = new Map(nodes.map((n) => [n.id, n]));
  const dt = D.meta.control_dt_s || 0.02;
  const tEnd = Math.max(D.t_end, dt);
  const objColor = {};
  let T = 0;
  let selected = null;
  const collapsed = new Set();

  // ---- status lookup -------------------------------------------------------------------
  function lastAtOrBefore(list, t) {
    // index of the last entry whose time (entry[0] or entry.t) is <= t, or -1
    let lo = 0, hi = list.length - 1, best = -1;
    while (lo <= hi) {
      const mid = (lo + hi) >> 1;
      const tm = Array.isArray(list[mid]) ? list[mid][0] : list[mid].t;
      if (tm <= t + 1e-9) { best = mid; lo = mid + 1; } else { hi = mid - 1; }
    }
    return best;
  }
  function statusAt(id, t) {
    const hist = D.status[id] || [];
    const i = lastAtOrBefore(hist, t);
    return i < 0 ? { status: "INVALID", feedback: "", index: -1 } : { status: hist[i][2], feedback: hist[i][3], index: i };
  }
  function leavesUnder(id) {
    const n = byId.get(id);
    if (!n) return [];
    if (!n.children.length) return [id];
    return n.children.flatMap(leavesUnder);
  }
  function ancestors(id) {
    const out = [];
    let n = byId.get(id);
    while (n && n.parent) { out.push(n.parent); n = byId.get(n.parent); }
    return out;
  }
  const fmt = (x, d = 2) => (x === null || x === undefined ? "-" : Number(x).toFixed(d));
  const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" }[c]));

  // ---- header -----------------------------------------------------------------------------
  function renderHeader() {
    const m = D.meta, r = D.result;
    const verdict = r ? (r.success ? "SUCCESS" : "FAILURE") : "INCOMPLETE";
    let why = r ? esc(r.reason) : "the trace ends before the result (run cut off)";
    if (r && !r.success && r.failure_class) why += `<span class="cls" id="failure-class">${esc(r.failure_class)}</span>`;
    const chips = [
      `<span class="rep" id="repair-count">${D.repairs.length} repair${D.repairs.length === 1 ? "" : "s"}</span>`,
      `<span class="int">${D.interference.length} interference${D.interference.length === 1 ? "" : "s"}</span>`,
      r ? `<span>${fmt(r.sim_time_s, 1)} s simulated · ${fmt(r.wall_s, 1)} s wall</span>` : "",
    ].join("");
    const jump = D.failure ? `<button id="jump-failure" type="button">jump to failure ▸</button>` : "";
    $("header").innerHTML =
      `<span class="task">${esc(m.task)}</span>` +
      `<span class="meta">seed ${m.seed} · ${esc(m.setting)} · ${esc(m.method)}</span>` +
      `<span id="verdict" class="${verdict}">${verdict}</span>` +
      `<span id="reason"><span class="why">${why}</span></span>` +
      `<span class="chips">${chips}</span>${jump}`;
    if (D.failure) {
      $("jump-failure").addEventListener("click", () => {
        if (D.failure.node) { revealNode(D.failure.node); select(D.failure.node); }
        setTime(D.failure.t);
      });
    }
  }

  // ---- tree -------------------------------------------------------------------------------
  const rows = new Map();
  const repairsByNode = {};
  for (const rep of D.repairs) (repairsByNode[rep.node] = repairsByNode[rep.node] || []).push(rep);

  function badgeOf(n) {
    if (n.kind === "sequence" && n.skill) {
      const skill = D.meta.skills.find((s) => s.name === n.skill);
      return skill ? `<span class="badge ${skill.type}">${skill.type}</span>` : "";
    }
    if (n.kind === "sequence" || n.kind === "parallel") {
      return `<span class="badge">${n.kind === "parallel" ? "⇉" : "→"}</span>`;
    }
    if (n.kind === "reobserve") return `<span class="badge">◎</span>`;
    return "";
  }
  function buildTree() {
    const tree = $("tree");
    tree.innerHTML = "";
    for (const n of nodes) {
      const row = document.createElement("div");
      row.className = "node";
      row.dataset.nodeId = n.id;
      row.dataset.status = "INVALID";
      row.style.paddingLeft = `${6 + n.depth * 14}px`;
      row.title = `${n.name} (${n.id})`;
      const nRep = (repairsByNode[n.id] || []).length;
      const times = D.times[n.id];
      row.innerHTML =
        `<span class="toggle">${n.children.length ? "▾" : ""}</span>` +
        `<span class="dot"></span><span class="name">${esc(n.name)}</span>${badgeOf(n)}` +
        (nRep ? `<span class="badge repair" title="repairs">⟲ ${nRep}</span>` : "") +
        `<span class="minis"></span>` +
        `<span class="ms">${times ? fmt(times.total_s * 1000, 0) + " ms" : ""}</span>`;
      row.querySelector(".toggle").addEventListener("click", (ev) => {
        ev.stopPropagation();
        toggle(n.id);
      });
      row.addEventListener("click", () => select(n.id));
      tree.appendChild(row);
      rows.set(n.id, row);
    }
  }
  function toggle(id) {
    if (collapsed.has(id)) collapsed.delete(id); else collapsed.add(id);
    updateVisibility();
    updateTree();
  }
  function revealNode(id) {
    for (const a of ancestors(id)) collapsed.delete(a);
    updateVisibility();
  }
  function updateVisibility() {
    for (const n of nodes) {
      const row = rows.get(n.id);
      const hidden = ancestors(n.id).some((a) => collapsed.has(a));
      row.style.display = hidden ? "none" : "";
      row.querySelector(".toggle").textContent = n.children.length ? (collapsed.has(n.id) ? "▸" : "▾") : "";
    }
  }
  function updateTree() {
    for (const n of nodes) {
      const row = rows.get(n.id);
      const st = statusAt(n.id, T).status;
      row.dataset.status = st;
      row.querySelector(".dot").className = `dot s-${st}`;
      const minis = row.querySelector(".minis");
      if (collapsed.has(n.id)) {
        minis.innerHTML = leavesUnder(n.id).map((l) => `<i class="s-${statusAt(l, T).status}"></i>`).join("");
      } else if (minis.innerHTML) {
        minis.innerHTML = "";
      }
    }
  }
  function initialCollapse() {
    // collapse each skill's leaf sequence, except the one holding the failure
    const keep = new Set(D.failure && D.failure.node ? ancestors(D.failure.node) : []);
    for (const n of nodes) {
      const parent = n.parent ? byId.get(n.parent) : null;
      const skillBody = n.kind === "sequence" && n.skill && parent && (parent.kind === "plan" || !parent.skill);
      if (skillBody && !keep.has(n.id)) collapsed.add(n.id);
    }
  }

  // ---- details ------------------------------------------------------------------------------
  function select(id) {
    selected = id;
    for (const [nid, row] of rows) row.classList.toggle("selected", nid === id);
    renderDetails();
  }
  function shortValue(v) {
    const s = JSON.stringify(v);
    return s.length > 220 ? s.slice(0, 217) + "…" : s;
  }
  function renderDetails() {
    const body = $("details-body");
    if (!selected) return;
    const n = byId.get(selected);
    const now = statusAt(n.id, T);
    const hist = D.status[n.id] || [];
    const bb = D.blackboard[n.id] || [];
    const times = D.times[n.id];
    const skill = n.skill ? D.meta.skills.find((s) => s.name === n.skill) : null;
    let html =
      `<h3 id="details-name">${esc(n.name)}</h3>` +
      `<div class="kv"><div>id</div><div><code>${esc(n.id)}</code></div>` +
      `<div>kind</div><div>${esc(n.kind)}</div>` +
      (skill ? `<div>skill</div><div>${esc(skill.name)} (${skill.type}, ${skill.arms.join(" + ")}, object ${esc(skill.object)})</div>` : "") +
      (times ? `<div>time</div><div id="details-time">${fmt(times.total_s * 1000, 1)} ms wall over ${times.ticks} tick${times.ticks === 1 ? "" : "s"}</div>` : "") +
      `</div>` +
      `<div class="now">at t = ${fmt(T)} s: <span class="pill" id="details-status" style="background:${STATUS_COLOR[now.status]}">${now.status}</span>` +
      (now.feedback ? ` <span id="details-feedback">${esc(now.feedback)}</span>` : "") + `</div>`;
    const reps = repairsByNode[n.id] || [];
    if (reps.length) {
      html += `<h4>Repairs</h4><table>` + reps.map((r) =>
        `<tr><td class="t" data-t="${r.t_s}">${fmt(r.t_s)}</td><td>${esc(r.cause)}</td></tr>`).join("") + `</table>`;
    }
    html += `<h4>Status history (${hist.length})</h4>`;
    html += hist.length
      ? `<table id="details-history">` + hist.map((h, i) => {
          const cls = i === now.index ? "current" : (h[0] > T + 1e-9 ? "future" : "");
          return `<tr class="${cls}"><td class="t" data-t="${h[0]}">${fmt(h[0])}</td>` +
            `<td><span class="pill" style="background:${STATUS_COLOR[h[2]]}">${h[2]}</span></td><td>${esc(h[3])}</td></tr>`;
        }).join("") + `</table>`
      : `<p class="muted">never ticked</p>`;
    if (bb.length) {
      html += `<h4>Blackboard writes (${bb.length})</h4><table>` + bb.slice(-40).map((b) =>
        `<tr class="${b[0] > T + 1e-9 ? "future" : ""}"><td class="t" data-t="${b[0]}">${fmt(b[0])}</td>` +
        `<td><b>${esc(b[1])}</b><br><code>${esc(shortValue(b[2]))}</code></td></tr>`).join("") + `</table>`;
    }
    body.innerHTML = html;
    for (const td of body.querySelectorAll("td.t")) td.addEventListener("click", () => setTime(Number(td.dataset.t)));
  }

  // ---- camera frame --------------------------------------------------------------------------
  const images = D.frames.map((f) => { const im = new Image(); im.src = f.img; return im; });
  const allObjects = [...new Set(D.frames.flatMap((f) => Object.keys(f.masks).concat(Object.keys(f.anchors))))];
  allObjects.forEach((o, i) => { objColor[o] = OBJ_COLORS[i % OBJ_COLORS.length]; });
  function frameIndex(t) { return Math.max(0, lastAtOrBefore(D.frames, t)); }
  function drawFrame() {
    const canvas = $("frame-canvas");
    const W = D.meta.camera.width, H = D.meta.camera.height;
    if (canvas.width !== W) { canvas.width = W; canvas.height = H; }
    const ctx = canvas.getContext("2d");
    ctx.fillStyle = "#111";
    ctx.fillRect(0, 0, W, H);
    if (!D.frames.length) { $("frame-time").textContent = "no frames"; return; }
    const i = frameIndex(T);
    const f = D.frames[i];
    const im = images[i];
    if (im.complete && im.naturalWidth) ctx.drawImage(im, 0, 0, W, H);
    else im.onload = () => drawFrame();
    for (const [obj, poly] of Object.entries(f.masks)) {
      if (!poly.length) continue;
      const age = f.t - (f.perceived[obj] ?? f.t);
      const stale = age > STALE_S;
      ctx.save();
      ctx.beginPath();
      poly.forEach(([u, v], k) => (k ? ctx.lineTo(u, v) : ctx.moveTo(u, v)));
      ctx.closePath();
      ctx.globalAlpha = stale ? 0.08 : 0.2;
      ctx.fillStyle = objColor[obj];
      ctx.fill();
      ctx.globalAlpha = stale ? 0.6 : 1;
      ctx.setLineDash(stale ? [6, 5] : []);
      ctx.lineWidth = 2;
      ctx.strokeStyle = objColor[obj];
      ctx.stroke();
      ctx.restore();
    }
    for (const [obj, a] of Object.entries(f.anchors)) {
      const [u, v] = a.uv;
      const c = objColor[obj] || "#fff";
      ctx.save();
      ctx.lineWidth = 2.5;
      ctx.strokeStyle = "#000";
      ctx.beginPath(); ctx.arc(u, v, 8, 0, 2 * Math.PI); ctx.stroke();
      ctx.strokeStyle = c;
      ctx.lineWidth = 2;
      ctx.beginPath(); ctx.arc(u, v, 8, 0, 2 * Math.PI); ctx.stroke();
      ctx.beginPath(); ctx.moveTo(u - 13, v); ctx.lineTo(u + 13, v); ctx.moveTo(u, v - 13); ctx.lineTo(u, v + 13); ctx.stroke();
      const p = a.pos_m.map((x) => x.toFixed(3)).join(", ");
      const age = a.t_s !== undefined ? f.t - a.t_s : 0;
      const label = `${obj} (${p}) m` + (age > STALE_S ? `, seen ${age.toFixed(1)} s ago` : "");
      ctx.font = "bold 13px system-ui, sans-serif";
      const w = ctx.measureText(label).width;
      let lx = u + 12;
      if (lx + w + 8 > W) lx = Math.max(0, u - 12 - w - 8);
      ctx.fillStyle = "#000000b0";
      ctx.fillRect(lx, v - 26, w + 8, 18);
      ctx.fillStyle = c;
      ctx.fillText(label, lx + 4, v - 12);
      ctx.restore();
    }
    // banners: repairs and interference near this time
    const banners = [];
    for (const e of D.interference) if (T >= e.t_s - 1e-9 && T < e.t_s + 1.0) {
      const d = Math.hypot(e.offset_m[0], e.offset_m[1]) * 100;
      banners.push(["#8a4fff", `INTERFERENCE: object moved ${d.toFixed(1)} cm`]);
    }
    for (const r of D.repairs) if (T >= r.t_s - 1e-9 && T < r.t_s + 1.0) {
      banners.push(["#ff7a1a", r.cause.startsWith("other arm")
        ? `OTHER ARM after ${r.skill}: ${r.cause.slice("other arm: ".length)}`
        : `REPAIR ${r.skill}: re-planned, anchor moved ${(r.deviation_m * 1000).toFixed(0)} mm`]);
    }
    if (D.failure && T >= D.failure.t - 1e-9) banners.push(["#d63b3b", `FAILURE: ${D.failure.name}: ${D.failure.message}`]);
    ctx.font = "bold 15px system-ui, sans-serif";
    banners.forEach(([color, text], k) => {
      const y = H - 12 - k * 28;
      const w = Math.min(ctx.measureText(text).width + 16, W - 16);
      ctx.fillStyle = color; ctx.fillRect(8, y - 20, w, 25);
      ctx.fillStyle = "#fff"; ctx.fillText(text, 16, y - 2, W - 32);
    });
    ctx.font = "bold 15px system-ui, sans-serif";
    ctx.fillStyle = "#000000a0"; ctx.fillRect(8, 8, 118, 24);
    ctx.fillStyle = "#fff"; ctx.fillText(`t = ${f.t.toFixed(2)} s`, 16, 26);
    $("frame-time").textContent = `frame ${i + 1}/${D.frames.length} @ ${f.t.toFixed(2)} s`;
  }
  function renderLegend() {
    $("legend").innerHTML = "perceived by the grounder:" + allObjects.map((o) =>
      `<span class="sw" style="background:${objColor[o]}"></span>${esc(o)}`).join("") +
      ` <span class="muted">· solid = mask from this instant, dashed = last mask (object not re-segmented since) · ⊕ anchor</span>`;
  }
  function activeLine() {
    // the deepest RUNNING leaves at T: what the robot is doing
    const running = nodes.filter((n) => !n.children.length && statusAt(n.id, T).status === "RUNNING");
    const el = $("active-line");
    if (!running.length) {
      const root = statusAt(nodes[0].id, T).status;
      el.innerHTML = `tree <b>${root}</b>`;
      return;
    }
    el.innerHTML = "active: " + running.map((n) => {
      const fb = statusAt(n.id, T).feedback;
      return `<b>${esc(n.skill || "")}</b> › ${esc(n.name)}${fb ? ` <span class="muted">(${esc(fb)})</span>` : ""}`;
    }).join(" &nbsp;|&nbsp; ");
  }

  // ---- timeline ------------------------------------------------------------------------------
  const LABEL_W = 172;
  const skillRows = D.meta.skills.map((s) => {
    const top = nodes.find((n) => n.skill === s.name);
    return { skill: s, id: top ? top.id : null };
  }).filter((r) => r.id);
  function setupCanvas(canvas) {
    const rect = canvas.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(50, Math.round(rect.width)), h = Math.max(50, Math.round(rect.height));
    if (canvas.width !== w * dpr) { canvas.width = w * dpr; canvas.height = h * dpr; }
    const ctx = canvas.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    return { ctx, w, h };
  }
  function drawTimeline() {
    const canvas = $("timeline");
    const { ctx, w, h } = setupCanvas(canvas);
    const x0 = LABEL_W, x1 = w - 12;
    const X = (t) => x0 + (t / tEnd) * (x1 - x0);
    const nMarks = D.interference.length + D.repairs.length + (D.failure ? 1 : 0);
    const top = nMarks > 1 ? 30 : 18, rowH = Math.min(18, (h - top - 18) / Math.max(1, skillRows.length));
    ctx.font = "11px system-ui, sans-serif";
    // time axis
    ctx.fillStyle = "#6b7384"; ctx.strokeStyle = "#eceff3";
    const step = tEnd > 30 ? 5 : tEnd > 12 ? 2 : 1;
    for (let t = 0; t <= tEnd + 1e-9; t += step) {
      ctx.beginPath(); ctx.moveTo(X(t), top - 4); ctx.lineTo(X(t), h - 14); ctx.stroke();
      ctx.fillText(`${t}s`, X(t) - 6, h - 3);
    }
    skillRows.forEach((row, k) => {
      const y = top + k * rowH;
      ctx.fillStyle = "#1d2330";
      const arms = row.skill.arms.map((a) => a[0].toUpperCase()).join("+");
      ctx.fillText(`${row.skill.name}`, 6, y + rowH * 0.7, LABEL_W - 62);
      ctx.fillStyle = row.skill.arms.length > 1 ? "#6b7384" : (ARM_COLOR[row.skill.arms[0]] || "#6b7384");
      ctx.fillText(arms, LABEL_W - 54, y + rowH * 0.7);
      ctx.fillStyle = row.skill.type === "SC" ? "#2456a8" : "#2e7a3c";
      ctx.fillText(row.skill.type, LABEL_W - 24, y + rowH * 0.7);
      // consecutive records of one status (feedback changes) make one bar
      const hist = (D.status[row.id] || []).filter((e, i, all) => i === 0 || all[i - 1][2] !== e[2]);
      for (let i = 0; i < hist.length; i++) {
        const [t, , st] = hist[i];
        const tNext = i + 1 < hist.length ? hist[i + 1][0] : tEnd;
        if (st === "INVALID") continue;
        ctx.fillStyle = STATUS_COLOR[st];
        const hh = st === "SUCCESS" ? rowH * 0.25 : rowH * 0.7;
        ctx.fillRect(X(t), y + (rowH - hh) / 2, Math.max(2, X(tNext) - X(t)), hh);
      }
    });
    const labelEnds = [];  // right end of the labels drawn on each marker line
    const mark = (t, color, label) => {
      ctx.strokeStyle = color; ctx.fillStyle = color; ctx.lineWidth = 2;
      ctx.setLineDash([4, 3]);
      ctx.beginPath(); ctx.moveTo(X(t), 2); ctx.lineTo(X(t), h - 14); ctx.stroke();
      ctx.setLineDash([]);
      ctx.font = "bold 11px system-ui, sans-serif";
      const w = ctx.measureText(label).width;
      let lane = labelEnds.findIndex((end) => end < X(t) - 2);
      if (lane < 0) { lane = labelEnds.length; labelEnds.push(0); }
      labelEnds[lane] = X(t) + 8 + w;
      const y = 11 + lane * 12;
      ctx.beginPath(); ctx.moveTo(X(t) - 5, y - 9); ctx.lineTo(X(t) + 5, y - 9); ctx.lineTo(X(t), y - 1); ctx.fill();
      ctx.fillStyle = "#ffffffd0"; ctx.fillRect(X(t) + 6, y - 10, w + 4, 12);
      ctx.fillStyle = color; ctx.fillText(label, X(t) + 8, y);
      ctx.lineWidth = 1;
    };
    for (const e of D.interference) mark(e.t_s, "#8a4fff", "interference");
    for (const r of D.repairs) mark(r.t_s, "#ff7a1a", `repair ${r.skill}`);
    if (D.failure) mark(D.failure.t, "#d63b3b", "✕ failure");
    // cursor
    ctx.strokeStyle = "#1d2330"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(X(T), 0); ctx.lineTo(X(T), h - 14); ctx.stroke();
    ctx.lineWidth = 1;
    canvas.dataset.x0 = x0; canvas.dataset.x1 = x1;
  }

  // ---- plots -----------------------------------------------------------------------------------
  const R = D.robot;
  const speed = {};
  for (const a of R.arms) {
    const p = R.tcp[a];
    speed[a] = p.map((_, i) => {
      const j0 = Math.max(0, i - 2), j1 = Math.min(p.length - 1, i + 2);
      const dtt = R.t[j1] - R.t[j0];
      return dtt > 0 ? Math.hypot(p[j1][0] - p[j0][0], p[j1][1] - p[j0][1], p[j1][2] - p[j0][2]) / dtt : 0;
    });
  }
  function plot(id, title, series, unit) {
    const canvas = $(id);
    const { ctx, w, h } = setupCanvas(canvas);
    const padL = 38, padR = 6, padT = 18, padB = 16;
    let lo = Infinity, hi = -Infinity;
    for (const s of series) for (const v of s.y) if (v !== null && isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    if (!isFinite(lo)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-6) { hi += 0.5; lo -= 0.5; }
    const m = (hi - lo) * 0.06; lo -= m; hi += m;
    const X = (t) => padL + (t / tEnd) * (w - padL - padR);
    const Y = (v) => padT + (1 - (v - lo) / (hi - lo)) * (h - padT - padB);
    ctx.font = "bold 11px system-ui, sans-serif"; ctx.fillStyle = "#1d2330";
    ctx.fillText(title, padL, 12);
    ctx.font = "10px system-ui, sans-serif"; ctx.fillStyle = "#6b7384";
    ctx.fillText(hi.toFixed(2), 2, padT + 8); ctx.fillText(lo.toFixed(2), 2, h - padB);
    ctx.fillText(unit, 2, (padT + h - padB) / 2);
    ctx.strokeStyle = "#e3e6ec"; ctx.strokeRect(padL, padT, w - padL - padR, h - padT - padB);
    for (const e of D.repairs) { ctx.fillStyle = "#ff7a1a55"; ctx.fillRect(X(e.t_s) - 1, padT, 2, h - padT - padB); }
    for (const e of D.interference) { ctx.fillStyle = "#8a4fff55"; ctx.fillRect(X(e.t_s) - 1, padT, 2, h - padT - padB); }
    if (D.failure) { ctx.fillStyle = "#d63b3b88"; ctx.fillRect(X(D.failure.t) - 1, padT, 2, h - padT - padB); }
    let legendX = padL + ctx.measureText(title).width + 60;
    for (const s of series) {
      ctx.strokeStyle = s.color; ctx.lineWidth = s.width || 1.4;
      ctx.setLineDash(s.dash || []);
      ctx.beginPath();
      let started = false;
      for (let i = 0; i < R.t.length; i++) {
        const v = s.y[i];
        if (v === null || v === undefined) { started = false; continue; }
        if (!started) { ctx.moveTo(X(R.t[i]), Y(v)); started = true; } else ctx.lineTo(X(R.t[i]), Y(v));
      }
      ctx.stroke();
      ctx.setLineDash([]);
      if (s.label && legendX < w - 40) {
        ctx.fillStyle = s.color; ctx.fillText(s.label, legendX, 12);
        legendX += ctx.measureText(s.label).width + 8;
      }
    }
    ctx.lineWidth = 1;
    // cursor and values at T
    const i = Math.max(0, lastAtOrBefore(R.t.map((t) => [t]), T));
    ctx.strokeStyle = "#1d2330"; ctx.lineWidth = 1.5;
    ctx.beginPath(); ctx.moveTo(X(T), padT); ctx.lineTo(X(T), h - padB); ctx.stroke();
    ctx.lineWidth = 1;
    for (const s of series) {
      const v = s.y[i];
      if (v === null || v === undefined || !s.dot) continue;
      ctx.fillStyle = s.color; ctx.beginPath(); ctx.arc(X(R.t[i]), Y(v), 3, 0, 2 * Math.PI); ctx.fill();
    }
    canvas.dataset.x0 = padL; canvas.dataset.x1 = w - padR;
  }
  const XYZ_DASH = [[], [5, 3], [1.5, 2.5]];
  function drawPlots() {
    if (!R.t.length) return;
    const tcp = [];
    R.arms.forEach((a) => ["x", "y", "z"].forEach((c, k) => tcp.push({
      y: R.tcp[a].map((p) => (p ? p[k] : null)), color: ARM_COLOR[a] || "#555", dash: XYZ_DASH[k],
      label: k === 0 ? `${a} x─ y╌ z┈` : "", dot: true,
    })));
    plot("plot-tcp", "TCP position", tcp, "m");
    plot("plot-speed", "TCP speed", R.arms.map((a) => ({ y: speed[a], color: ARM_COLOR[a], label: a, width: 1.8, dot: true })), "m/s");
    const joints = [];
    R.arms.forEach((a) => {
      const n = (R.q[a][0] || []).length;
      for (let j = 0; j < n; j++) joints.push({
        y: R.q[a].map((q) => (q ? q[j] : null)), color: ARM_COLOR[a], dash: j % 2 ? [4, 2] : [],
        width: 1, label: j === 0 ? `${a} q1..q${n}` : "",
      });
    });
    plot("plot-joints", "Joint angles", joints, "rad");
    plot("plot-gripper", "Gripper opening", R.arms.map((a) => ({
      y: R.gripper[a].map((g) => (g === null ? null : g * 1000)), color: ARM_COLOR[a], label: a, width: 1.8, dot: true,
    })), "mm");
  }

  // ---- time control ------------------------------------------------------------------------------
  const scrubber = $("scrubber");
  scrubber.max = String(Math.round(tEnd / dt));
  function setTime(t) {
    T = Math.min(Math.max(0, t), tEnd);
    scrubber.value = String(Math.round(T / dt));
    $("time-label").textContent = `t = ${T.toFixed(2)} s / ${tEnd.toFixed(2)} s`;
    document.body.dataset.time = T.toFixed(3);
    updateTree();
    drawFrame();
    activeLine();
    drawTimeline();
    drawPlots();
    renderDetails();
  }
  scrubber.addEventListener("input", () => setTime(Number(scrubber.value) * dt));
  const frameTimes = D.frames.map((f) => f.t);
  function stepFrame(dir) {
    if (!frameTimes.length) { setTime(T + dir * dt); return; }
    if (dir > 0) { const nxt = frameTimes.find((t) => t > T + 1e-6); setTime(nxt === undefined ? tEnd : nxt); }
    else { const prev = [...frameTimes].reverse().find((t) => t < T - 1e-6); setTime(prev === undefined ? 0 : prev); }
  }
  document.addEventListener("keydown", (ev) => {
    if (ev.key === "ArrowRight" || ev.key === "ArrowLeft") {
      ev.preventDefault();
      const dir = ev.key === "ArrowRight" ? 1 : -1;
      if (ev.shiftKey) setTime(T + dir * dt); else stepFrame(dir);
    } else if (ev.key === "Home") { ev.preventDefault(); setTime(0); }
    else if (ev.key === "End") { ev.preventDefault(); setTime(tEnd); }
    else if (ev.key === " ") { ev.preventDefault(); togglePlay(); }
  });
  function clickToTime(canvas, ev) {
    const rect = canvas.getBoundingClientRect();
    const x0 = Number(canvas.dataset.x0), x1 = Number(canvas.dataset.x1);
    const x = ev.clientX - rect.left;
    if (x < x0) return;
    setTime(((x - x0) / (x1 - x0)) * tEnd);
  }
  for (const id of ["timeline", "plot-tcp", "plot-speed", "plot-joints", "plot-gripper"]) {
    const c = $(id);
    let dragging = false;
    c.addEventListener("mousedown", (ev) => { dragging = true; clickToTime(c, ev); });
    c.addEventListener("mousemove", (ev) => { if (dragging) clickToTime(c, ev); });
    window.addEventListener("mouseup", () => { dragging = false; });
  }
  let playing = null;
  function togglePlay() {
    if (playing) { cancelAnimationFrame(playing); playing = null; $("play").innerHTML = "&#9654;"; return; }
    let last = performance.now();
    if (T >= tEnd - 1e-6) setTime(0);
    const loop = (now) => {
      setTime(T + (now - last) / 1000);
      last = now;
      if (T >= tEnd - 1e-6) { playing = null; $("play").innerHTML = "&#9654;"; return; }
      playing = requestAnimationFrame(loop);
    };
    $("play").innerHTML = "&#10074;&#10074;";
    playing = requestAnimationFrame(loop);
  }
  $("play").addEventListener("click", togglePlay);
  $("expand-all").addEventListener("click", () => { collapsed.clear(); updateVisibility(); updateTree(); });
  $("collapse-all").addEventListener("click", () => {
    collapsed.clear(); initialCollapse(); updateVisibility(); updateTree();
  });
  window.addEventListener("resize", () => { drawTimeline(); drawPlots(); });

  // ---- start ---------------------------------------------------------------------------------------
  renderHeader();
  buildTree();
  initialCollapse();
  updateVisibility();
  renderLegend();
  const start = D.failure ? D.failure.t : (D.repairs.length ? D.repairs[0].t_s : tEnd * 0.4);
  select(D.failure && D.failure.node ? D.failure.node : nodes[0].id);
  setTime(start);
  window.vlbcViewer = { setTime, select, get time() { return T; } };
  document.body.dataset.ready = "1";
})();
