"use strict";
// bt trace viewer: the state at a tick is rebuilt from the nearest checkpoint plus the ops since
// (see bt/view/model.py for the data layout).
(function () {
  const D = JSON.parse(document.getElementById("bt-data").textContent);
  const STATUS = ["INVALID", "RUNNING", "SUCCESS", "FAILURE"];
  const OP_STATUS = 0, OP_FEEDBACK = 1, OP_ERROR = 2, OP_START = 3;
  const N = D.nodes.length, T = D.times.length;
  const ops = Int32Array.from(D.ops), tickStart = Int32Array.from(D.tick_start);
  const K = 128; // ticks between checkpoints

  // -- state reconstruction ----------------------------------------------------------------------------
  function emptyState() {
    return { status: new Uint8Array(N), feedback: new Int32Array(N), error: new Int32Array(N), upto: 0 };
  }
  function apply(state, fromOp, toOp) {
    const s = state.status, f = state.feedback, e = state.error;
    for (let i = fromOp; i < toOp; i++) {
      const node = ops[3 * i], kind = ops[3 * i + 1], value = ops[3 * i + 2];
      if (kind === OP_STATUS) s[node] = value;
      else if (kind === OP_FEEDBACK) f[node] = value;
      else if (kind === OP_ERROR) e[node] = value;
      else if (kind === OP_START) e[node] = 0;
    }
  }
  // checkpoint c holds the state before tick c*K (ops [0, tickStart[c*K]))
  const checkpoints = [];
  (function buildCheckpoints() {
    const st = emptyState();
    for (let c = 0; c * K < T; c++) {
      const to = tickStart[c * K];
      apply(st, st.upto, to); st.upto = to;
      checkpoints.push({ status: st.status.slice(), feedback: st.feedback.slice(), error: st.error.slice(), upto: to });
    }
  })();
  const work = emptyState();
  let workTick = -1;
  function stateAt(tick) { // state after every op of ticks 0..tick
    const target = tickStart[tick + 1];
    if (workTick >= 0 && tick >= workTick && target - work.upto <= K * 8) {
      apply(work, work.upto, target);
    } else {
      const cp = checkpoints[Math.floor((tick + 1) / K)] || checkpoints[checkpoints.length - 1];
      work.status.set(cp.status); work.feedback.set(cp.feedback); work.error.set(cp.error);
      apply(work, cp.upto, target);
    }
    work.upto = target; workTick = tick;
    return work;
  }

  // -- events ------------------------------------------------------------------------------------------
  const events = [];
  for (const ev of D.barrier_events) {
    const what = ev.event + (ev.reason ? ": " + ev.reason : "");
    events.push({ tick: ev.tick, kind: ev.event, agents: ev.agents, text: `${ev.barrier} ${what} (${ev.agents.join(", ")}, gen ${ev.generation})` });
  }
  for (const er of D.errors) {
    events.push({ tick: er.tick, node: er.node, kind: "error", agents: [er.path.split("/")[0]], text: `error ${er.path}: ${er.text}` });
  }
  events.sort((a, b) => a.tick - b.tick);
  const eventTicks = [...new Set(events.map(e => e.tick))];

  // -- page ----------------------------------------------------------------------------------------------
  const $ = id => document.getElementById(id);
  const summary = D.summary;
  const verdict = summary ? (summary.success === true ? '<span class="ok">success</span>' : summary.success === false ? '<span class="bad">failed</span>' : (summary.exit_reason || "")) : '<span class="bad">unfinished run</span>';
  $("title").innerHTML = `${esc(D.scenario || "trace")} · seed ${esc(String(D.seed))} · scene ${esc(String(D.scene))} · ${verdict}`;
  function esc(s) { return String(s).replace(/[&<>"]/g, c => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]); }

  // Trees: one scroll box per agent with fixed-height rows; only the rows in view exist in the page, so a
  // 2,000-node tree costs what its visible rows cost.
  const ROW = 24;
  const depth = new Int32Array(N);
  for (let i = 0; i < N; i++) depth[i] = D.nodes[i].parent >= 0 ? depth[D.nodes[i].parent] + 1 : 0;
  const panels = D.agents.map(agent => {
    const box = document.createElement("div");
    box.className = "agent"; box.dataset.agent = agent.name;
    box.innerHTML = `<h2>${esc(agent.name)} <span class="count">${agent.count} nodes</span></h2>`;
    const scroller = document.createElement("div"); scroller.className = "rows";
    scroller.style.height = Math.min(agent.count * ROW + 6, Math.max(240, window.innerHeight * 0.72)) + "px";
    const spacer = document.createElement("div"); spacer.className = "spacer"; spacer.style.height = agent.count * ROW + "px";
    scroller.appendChild(spacer); box.appendChild(scroller); $("trees").appendChild(box);
    const panel = { agent, scroller, spacer, pool: [] };
    scroller.addEventListener("scroll", () => paintPanel(panel, stateAt(current)));
    return panel;
  });
  const panelOf = new Int32Array(N);
  D.agents.forEach((a, k) => { for (let i = a.first; i < a.first + a.count; i++) panelOf[i] = k; });
  function rowLabel(n) {
    const sym = n.symbol || (n.kind === "decorator" ? "◇" : n.kind === "leaf" ? "" : "▣");
    let tag = n.tag && n.tag !== n.name ? n.tag : "";
    if (n.barrier) tag = "⇄ " + n.barrier;
    return (sym ? `<span class="sym">${sym}</span>` : "") + `<span class="name">${esc(n.name)}</span>` +
      (tag ? `<span class="tag">${esc(tag)}</span>` : "");
  }
  const labels = D.nodes.map(rowLabel);
  let nowSet = new Set();
  function paintPanel(panel, st) {
    const { agent, scroller, spacer, pool } = panel;
    const from = Math.max(0, Math.floor(scroller.scrollTop / ROW) - 4);
    const to = Math.min(agent.count, Math.ceil((scroller.scrollTop + scroller.clientHeight) / ROW) + 4);
    while (pool.length < to - from) {
      const row = document.createElement("div");
      row.innerHTML = '<span class="indent"></span><span class="label"></span><span class="fb"></span><span class="err"></span>';
      row._parts = row.children; row._node = -1; row._sig = "";
      spacer.appendChild(row); pool.push(row);
    }
    for (let k = 0; k < pool.length; k++) {
      const row = pool[k], i = agent.first + from + k;
      if (from + k >= to) { row.hidden = true; continue; }
      row.hidden = false;
      const status = STATUS[st.status[i]], fb = D.strings[st.feedback[i]], er = D.strings[st.error[i]];
      const sig = status + "|" + st.feedback[i] + "|" + st.error[i] + "|" + nowSet.has(i);
      if (row._node !== i) {
        const n = D.nodes[i];
        row._node = i; row._sig = "";
        row.className = "node " + n.kind + (n.tag === "Sync" ? " sync" : "");
        row.style.top = (from + k) * ROW + "px";
        row.dataset.path = n.path; row.dataset.index = i;
        row._parts[0].style.width = depth[i] * 18 + "px";
        row._parts[1].innerHTML = labels[i];
        row.title = n.path + (n.tag ? ` <${n.tag}>` : "");
      }
      if (row._sig === sig) continue;
      row._sig = sig;
      row.dataset.status = status;
      row.classList.toggle("now", nowSet.has(i));
      row._parts[2].textContent = fb; row._parts[2].title = fb;
      row._parts[3].textContent = er ? "error: " + er : ""; row._parts[3].title = er;
    }
  }
  function reveal(node) {
    if (node < 0) return;
    const panel = panels[panelOf[node]], k = node - panel.agent.first, sc = panel.scroller;
    if (k * ROW < sc.scrollTop || (k + 1) * ROW > sc.scrollTop + sc.clientHeight) sc.scrollTop = k * ROW - sc.clientHeight / 2;
  }

  // events list
  const evList = $("events"), evItems = [];
  for (const ev of events) {
    const li = document.createElement("li");
    li.className = "ev-" + ev.kind; li.dataset.tick = ev.tick;
    li.textContent = `#${ev.tick} ${D.times[ev.tick].toFixed(2)}s ${ev.text}`;
    li.title = li.textContent;
    li.addEventListener("click", () => { setTick(ev.tick); if (ev.node !== undefined) { reveal(ev.node); render(); } });
    evList.appendChild(li); evItems.push(li);
  }
  if (!events.length) evList.innerHTML = "<li>no barrier events or errors</li>";

  // summary and criteria
  if (summary) {
    const roots = Object.entries(summary.roots || {}).map(([a, s]) => `${esc(a)}: <b>${esc(s)}</b>`).join(", ");
    $("summary").innerHTML = `exit <b>${esc(summary.exit_reason)}</b> (code ${esc(summary.exit_code)}) after ${summary.ticks} ticks, ` +
      `${Number(summary.sim_time).toFixed(2)} s sim time<br>roots: ${roots}` +
      (summary.success !== null && summary.success !== undefined ? `<br>success: <b>${summary.success}</b>` : "") +
      (summary.failed_criteria && summary.failed_criteria.length ? `<br>failed: ${esc(summary.failed_criteria.join(", "))}` : "") +
      (summary.wall ? `<br>wall ${summary.wall.seconds} s (${summary.wall.realtime_factor}× real time)` : "");
    const failed = new Set(summary.failed_criteria || []);
    const table = $("criteria");
    for (const [key, value] of Object.entries(summary.criteria || {})) {
      const tr = document.createElement("tr");
      if (failed.has(key)) tr.className = "failed";
      const shown = typeof value === "number" && !Number.isInteger(value) ? value.toPrecision(4) : String(value);
      tr.innerHTML = `<td>${esc(key)}</td><td>${esc(shown)}</td>`;
      table.appendChild(tr);
    }
    if (!table.rows.length) table.innerHTML = "<tr><td>the scene has no criteria</td></tr>";
  } else {
    $("summary").textContent = "no summary line: the run did not finish writing its trace";
  }

  // -- timeline lanes ------------------------------------------------------------------------------------
  const canvas = $("lanes"), ctx = canvas.getContext("2d");
  const LANE = 16, TOP = 14;
  const COLORS = { INVALID: "#e0e0e0", RUNNING: "#ffcc80", SUCCESS: "#a5d6a7", FAILURE: "#ef9a9a" };
  const rootSegments = D.agents.map(a => {   // [tick, status] changes of each root
    const out = [[0, 0]];
    for (let t = 0; t < T; t++) for (let i = tickStart[t]; i < tickStart[t + 1]; i++)
      if (ops[3 * i] === a.first && ops[3 * i + 1] === OP_STATUS) out.push([t, ops[3 * i + 2]]);
    return out;
  });
  const agentRow = new Map(D.agents.map((a, i) => [a.name, i]));
  canvas.height = TOP + LANE * Math.max(1, D.agents.length) + 4;
  function xOf(tick, width) { return T > 1 ? 40 + (width - 48) * tick / (T - 1) : 40; }
  function tickOfX(x, width) { return Math.max(0, Math.min(T - 1, Math.round((x - 40) / (width - 48) * (T - 1)))); }
  let laneWidth = 0, laneCache = null;
  function drawLanes() {
    if (!laneWidth) laneWidth = canvas.clientWidth || 800;
    const width = laneWidth;
    if (canvas.width !== width) canvas.width = width;
    if (!laneCache || laneCache.width !== width) laneCache = drawStatic(width);
    ctx.clearRect(0, 0, width, canvas.height);
    ctx.drawImage(laneCache, 0, 0);
    ctx.font = "10px sans-serif"; ctx.textBaseline = "middle";
    const x = xOf(current, width);
    ctx.strokeStyle = "#1565c0"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(x, 0); ctx.lineTo(x, canvas.height); ctx.stroke();
    ctx.fillStyle = "#1565c0"; ctx.fillText(`${D.times[current].toFixed(2)} s`, Math.min(x + 4, width - 50), 6);
  }
  function drawStatic(width) {  // lanes and events: drawn once per width
    const off = document.createElement("canvas"); off.width = width; off.height = canvas.height;
    const ctx = off.getContext("2d");
    ctx.font = "10px sans-serif"; ctx.textBaseline = "middle";
    D.agents.forEach((a, row) => {
      const y = TOP + row * LANE;
      ctx.fillStyle = "#333"; ctx.fillText(a.name.slice(0, 6), 0, y + LANE / 2);
      const seg = rootSegments[row];
      for (let k = 0; k < seg.length; k++) {
        const x0 = xOf(seg[k][0], width), x1 = k + 1 < seg.length ? xOf(seg[k + 1][0], width) : width - 8;
        ctx.fillStyle = COLORS[STATUS[seg[k][1]]]; ctx.fillRect(x0, y + 3, Math.max(1, x1 - x0), LANE - 6);
      }
    });
    for (const ev of events) {
      const x = xOf(ev.tick, width);
      if (ev.kind === "release" || ev.kind === "break") {
        ctx.strokeStyle = ev.kind === "release" ? "#1b5e20" : "#b00020"; ctx.lineWidth = 2;
        const ys = ev.agents.map(a => agentRow.get(a)).filter(r => r !== undefined);
        const y0 = TOP + Math.min(...ys, 0) * LANE, y1 = TOP + (Math.max(...ys, 0) + 1) * LANE;
        ctx.beginPath(); ctx.moveTo(x, y0); ctx.lineTo(x, y1); ctx.stroke();
        if (ev.kind === "break") { ctx.fillStyle = "#b00020"; ctx.fillText("✖", x - 3, TOP - 6); }
      } else {
        for (const a of ev.agents) {
          const row = agentRow.get(a); if (row === undefined) continue;
          const y = TOP + row * LANE + LANE / 2;
          ctx.fillStyle = ev.kind === "error" ? "#b00020" : "#283593";
          ctx.beginPath();
          if (ev.kind === "arrive") { ctx.moveTo(x, y - 5); ctx.lineTo(x - 4, y + 4); ctx.lineTo(x + 4, y + 4); }
          else ctx.arc(x, y, 3.5, 0, 2 * Math.PI);
          ctx.fill();
        }
      }
    }
    return off;
  }
  let dragging = false;
  canvas.addEventListener("mousedown", e => { dragging = true; setTick(tickOfX(e.offsetX, canvas.clientWidth)); });
  window.addEventListener("mouseup", () => { dragging = false; });
  canvas.addEventListener("mousemove", e => {
    const t = tickOfX(e.offsetX, canvas.clientWidth);
    if (dragging) setTick(t);
    const near = events.filter(ev => Math.abs(xOf(ev.tick, canvas.clientWidth) - e.offsetX) < 4);
    canvas.title = `tick ${t} · ${D.times[t].toFixed(2)} s` + (near.length ? "\n" + near.slice(0, 6).map(ev => ev.text).join("\n") : "");
  });
  window.addEventListener("resize", () => { laneWidth = 0; drawLanes(); });

  // -- the selected tick ---------------------------------------------------------------------------------
  let current = 0;
  function render() {
    const st = stateAt(current);
    nowSet = new Set();
    for (let i = tickStart[current]; i < tickStart[current + 1]; i++)
      if (ops[3 * i + 1] === OP_STATUS || ops[3 * i + 1] === OP_START) nowSet.add(ops[3 * i]);
    for (const panel of panels) paintPanel(panel, st);
    $("tick-label").textContent = `tick ${current} / ${T - 1}`;
    $("time-label").textContent = `t = ${D.times[current].toFixed(3)} s`;
    $("scrubber").value = String(current);
    let lastPast = -1;
    evItems.forEach((li, k) => {
      const t = events[k].tick;
      const cls = "ev-" + events[k].kind + (t === current ? " current" : t < current ? " past" : " future");
      if (li.className !== cls) li.className = cls;
      if (t <= current) lastPast = k;
    });
    if (lastPast >= 0) { const li = evItems[lastPast]; const box = evList; if (li.offsetTop < box.scrollTop || li.offsetTop > box.scrollTop + box.clientHeight - 20) box.scrollTop = li.offsetTop - box.clientHeight / 2; }
    drawLanes();
  }
  function setTick(tick, fromVideo) {
    tick = Math.max(0, Math.min(T - 1, tick | 0));
    current = tick;
    render();
    if (!fromVideo) syncVideo();
    const hash = "#tick=" + tick;
    if (location.hash !== hash) history.replaceState(null, "", hash);
    document.body.dataset.tick = String(tick);
  }
  function tickAtTime(t) { // last tick whose time <= t
    let lo = 0, hi = T - 1;
    while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (D.times[mid] <= t + 1e-9) lo = mid; else hi = mid - 1; }
    return lo;
  }

  // -- video ---------------------------------------------------------------------------------------------
  const video = $("video");
  const hasVideo = !!D.video;
  if (hasVideo) {
    $("video-box").hidden = false;
    video.src = D.video.src;
  }
  function syncVideo() {
    if (!hasVideo || playing) return;
    const t = D.times[current];
    if (Math.abs(video.currentTime - t) > 0.5 / (D.video.fps || 15)) video.currentTime = t;
  }
  if (hasVideo) video.addEventListener("loadedmetadata", syncVideo);

  // -- playing -------------------------------------------------------------------------------------------
  let playing = false, playStartWall = 0, playStartSim = 0;
  function speed() { return parseFloat($("speed").value) || 1; }
  function play() {
    if (playing) return stop();
    if (current >= T - 1) setTick(0);
    playing = true; $("play").textContent = "❚❚";
    playStartWall = performance.now(); playStartSim = D.times[current];
    if (hasVideo) { video.playbackRate = speed(); video.currentTime = D.times[current]; video.play().catch(() => {}); }
    requestAnimationFrame(step);
  }
  function stop() {
    playing = false; $("play").textContent = "▶";
    if (hasVideo) video.pause();
    syncVideo();
  }
  function step() {
    if (!playing) return;
    const t = hasVideo && !video.paused ? video.currentTime : playStartSim + (performance.now() - playStartWall) / 1000 * speed();
    const tick = tickAtTime(t);
    if (tick !== current) setTick(tick, true);
    if (tick >= T - 1 || (hasVideo && video.ended)) { stop(); return; }
    requestAnimationFrame(step);
  }
  $("speed").addEventListener("change", () => { if (hasVideo) video.playbackRate = speed(); playStartWall = performance.now(); playStartSim = D.times[current]; });

  // -- input ---------------------------------------------------------------------------------------------
  function nextEvent(dir) {
    if (!eventTicks.length) return;
    let target;
    if (dir > 0) target = eventTicks.find(t => t > current);
    else target = [...eventTicks].reverse().find(t => t < current);
    if (target !== undefined) setTick(target);
  }
  $("scrubber").max = String(Math.max(0, T - 1));
  $("scrubber").addEventListener("input", e => setTick(parseInt(e.target.value, 10)));
  $("first").onclick = () => setTick(0);
  $("last").onclick = () => setTick(T - 1);
  $("back").onclick = () => setTick(current - 1);
  $("fwd").onclick = () => setTick(current + 1);
  $("prev-event").onclick = () => nextEvent(-1);
  $("next-event").onclick = () => nextEvent(1);
  $("play").onclick = play;
  document.addEventListener("keydown", e => {
    if (e.target.tagName === "SELECT" || e.ctrlKey || e.metaKey || e.altKey) return;
    const big = e.shiftKey ? 10 : 1;
    let handled = true;
    if (e.key === "ArrowRight") { if (playing) stop(); setTick(current + big); }
    else if (e.key === "ArrowLeft") { if (playing) stop(); setTick(current - big); }
    else if (e.key === "n") nextEvent(1);
    else if (e.key === "p") nextEvent(-1);
    else if (e.key === "Home") setTick(0);
    else if (e.key === "End") setTick(T - 1);
    else if (e.key === " ") play();
    else handled = false;
    if (handled) e.preventDefault();
  });
  function fromHash() {
    const m = /tick=(\d+)/.exec(location.hash);
    return m ? parseInt(m[1], 10) : null;
  }
  window.addEventListener("hashchange", () => { const t = fromHash(); if (t !== null && t !== current) setTick(t); });
  setTick(fromHash() ?? 0);
  window.btViewer = { setTick, stateAt: t => { const s = stateAt(t); return { status: Array.from(s.status, v => STATUS[v]) }; }, get tick() { return current; }, events };
  document.body.dataset.ready = "1";
})();
