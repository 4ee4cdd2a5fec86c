// kitfleet console: one script for every page. It asks the server for its view once
// (/api/view), then follows /api/stream (Server-Sent Events, at most ~10 snapshots a second,
// each already paged and filtered by the server). It only reads, unless the server put an
// operator's forms (#write, with the page's token) in the page: then it also submits orders
// and pushes skills, through POST /api/orders and /api/skills.
"use strict";

const app = document.getElementById("app");
const link = document.getElementById("link");

// The page's view and its parameters, from the path and the query string.
function route() {
  const path = location.pathname;
  const params = new URLSearchParams(location.search);
  let view = "fleet";
  if (path.startsWith("/cell/")) {
    view = "cell";
    params.set("cell", decodeURIComponent(path.slice(6)));
  } else if (path === "/orders") view = "orders";
  else if (path === "/skills") view = "skills";
  else if (path === "/events") view = "events";
  params.set("view", view);
  return { view, params };
}

let current = route();
let source = null;

function esc(s) {
  return String(s ?? "").replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]);
}

function clock(ms) {
  if (!ms) return "-";
  const d = new Date(ms);
  return d.toLocaleTimeString([], { hour12: false }) + "." + String(d.getMilliseconds()).padStart(3, "0");
}

function ago(ms, now) {
  if (!ms) return "-";
  const s = Math.max(0, (now - ms) / 1000);
  return s < 60 ? s.toFixed(1) + " s ago" : Math.round(s / 60) + " min ago";
}

function span(ms) {
  if (ms == null) return "-";
  const s = ms / 1000;
  return s < 120 ? s.toFixed(0) + " s" : (s / 60).toFixed(1) + " min";
}

// One colour per SKU, the same on every page.
function skuColour(sku) {
  // FNV-1a, then the golden angle: SKUs that differ by one letter get far-apart hues.
  let h = 2166136261;
  for (const c of String(sku)) h = Math.imul(h ^ c.charCodeAt(0), 16777619) >>> 0;
  return `hsl(${Math.round((h % 1000) * 137.508) % 360}, 70%, 50%)`;
}

function setParam(key, value) {
  const p = new URLSearchParams(location.search);
  if (value === "" || value == null || value === false) p.delete(key);
  else p.set(key, value);
  if (key !== "page") p.delete("page");
  history.replaceState(null, "", location.pathname + (p.toString() ? "?" + p : ""));
  current = route();
  connect();
}

function showDiff(skill, to) {
  const p = new URLSearchParams(location.search);
  p.set("skill", skill); p.set("to", to); p.set("from", to - 1);
  history.replaceState(null, "", location.pathname + "?" + p);
  current = route();
  connect();
}

function pager(paging) {
  if (!paging || paging.pages <= 1) return `<div class="pager muted small">${paging ? paging.total : 0} rows</div>`;
  const p = paging.page;
  return `<div class="pager">
    <button ${p === 0 ? "disabled" : ""} onclick="setParam('page', ${p - 1})">‹ prev</button>
    page ${p + 1} of ${paging.pages} (${paging.total} rows, ${paging.size} a page)
    <button ${p + 1 >= paging.pages ? "disabled" : ""} onclick="setParam('page', ${p + 1})">next ›</button></div>`;
}

function liveness(row) {
  if (row.liveness === "lost") return `<span class="badge lost-badge">LOST</span> <span class="small">since ${clock(row.lost_at_ms)}</span>`;
  if (row.liveness === "alive") return `<span class="badge alive">alive</span>`;
  return `<span class="badge unknown">unknown</span>`;
}

function health(row) {
  if (row.health === "quarantined") return `<span class="badge quarantined-badge">quarantined</span> <span class="small">until ${clock(row.quarantined_until_ms)}</span>`;
  if (row.health === "probe") return `<span class="badge quarantined-badge">quarantined (probe)</span>`;
  if (row.health === "healthy") return `<span class="healthy">healthy</span>${row.consecutive_failures ? ` <span class="small">(${row.consecutive_failures} failed)</span>` : ""}`;
  return `<span class="muted">-</span>`;
}

function verification(row) {
  const v = row.verification;
  if (!v) return "-";
  return v.passed ? `<span class="ok">ok</span> ${esc(v.action)}` : `<span class="fail">FAIL</span> ${esc(v.action)}: ${esc(v.reason)}`;
}

function stock(row) {
  return Object.entries(row.stock).map(([k, n]) => `<span title="${esc(k)}"><span class="swatch" style="background:${skuColour(k)}"></span>${esc(k.replace(/^sku_/, ""))} ${n}</span>`).join(" ") || "-";
}

function skills(row) {
  const versions = Object.entries(row.skill_versions).map(([k, v]) => `<span class="skill" data-skill="${esc(k)}" data-version="${v}">${esc(k)}@${v}</span>`).join(", ");
  return `<code>${esc(row.skill_set_hash.slice(0, 8))}</code> <span class="small">${versions}</span>`;
}

function rowClass(row) {
  if (row.liveness === "lost") return "lost";
  if (row.health === "quarantined" || row.health === "probe") return "quarantined";
  return "";
}

function renderFleet(v, now) {
  const t = v.totals;
  const rows = v.rows.map((r) => `<tr class="${rowClass(r)}" data-cell="${esc(r.cell)}" data-liveness="${r.liveness}" data-lost-at="${r.lost_at_ms ?? ""}" data-kits-built="${r.kits_built}" data-health="${r.health}">
    <td><a href="/cell/${encodeURIComponent(r.cell)}">${esc(r.cell)}</a></td><td>${liveness(r)}</td><td>${health(r)}</td>
    <td>${esc(r.state)}</td><td>${esc(r.kit) || "-"}</td><td>${esc(r.action) || "-"}</td><td>${verification(r)}</td>
    <td>${r.recoveries}</td><td>${stock(r)}</td><td>${skills(r)}</td><td class="kits-built">${r.kits_built}</td>
    <td>${esc(r.last_kit) || "-"}</td><td class="small">${ago(r.last_heard_ms, now)}</td></tr>`).join("");
  return `<h2>Fleet</h2>
    <div class="totals"><span>cells <b id="cells-total">${t.cells}</b></span><span>alive <b>${t.alive}</b></span>
    <span>lost <b class="${t.lost ? "fail" : ""}" id="cells-lost">${t.lost}</b></span><span>quarantined <b>${t.quarantined}</b></span>
    <span>kits built <b id="kits-built" data-value="${t.kits_built}">${t.kits_built}</b></span></div>
    ${pager(v.paging)}
    <table id="fleet"><thead><tr><th>cell</th><th>alive</th><th>health</th><th>state</th><th>kit</th><th>action</th>
    <th>last verification</th><th>recoveries</th><th>stock</th><th>skills</th><th>kits built</th><th>last kit</th><th>last update</th></tr></thead>
    <tbody>${rows || `<tr><td colspan="13" class="muted">no cell has said anything yet</td></tr>`}</tbody></table>`;
}

// The cell seen from above: x to the right, y up, in the workstation's metres.
function drawing(d) {
  if (!d) return `<p class="muted">No workstation document in kb-store to draw this cell from.</p>`;
  const [x0, y0, x1, y1] = d.bounds;
  const pad = 0.15, scale = 1600 / Math.max(0.1, x1 - x0 + 2 * pad);
  const slotR = Math.max(4, 0.045 * scale);
  const W = (x1 - x0 + 2 * pad) * scale, H = (y1 - y0 + 2 * pad) * scale;
  const X = (x) => (x - x0 + pad) * scale, Y = (y) => (y1 - y + pad) * scale;
  const rect = (o, cls) => `<rect class="obj ${cls}" data-name="${esc(o.name)}" x="${X(o.x - o.hx)}" y="${Y(o.y + o.hy)}" width="${2 * o.hx * scale}" height="${2 * o.hy * scale}"><title>${esc(o.name)}</title></rect>`;
  let svg = "";
  for (const o of d.objects) {
    if (o.class === "kit-tray") continue;
    const cls = o.class === "robot" ? "robot-base" : o.class;
    svg += rect(o, cls);
    // Only what is big enough to hold its name is labelled; the rest says it on hover.
    if (["work-table", "parts-tray", "box", "changing-station"].includes(o.class) && o.hx > 0.1)
      svg += `<text x="${X(o.x - o.hx) + 3}" y="${Y(o.y + o.hy) + 16}">${esc(o.name)}</text>`;
  }
  if (d.kit_tray) svg += rect(d.kit_tray, "kit-tray tray") + `<text x="${X(d.kit_tray.x - d.kit_tray.hx) + 3}" y="${Y(d.kit_tray.y - d.kit_tray.hy) - 3}">${esc(d.kit_tray.name)}${d.kit_tray.held ? " (held)" : d.kit_tray.rests_on ? " on " + esc(d.kit_tray.rests_on) : ""}</text>`;
  for (const s of d.slots) {
    const bad = s.issue && s.issue !== "ok";
    svg += `<circle class="slot ${s.part ? "filled" : "empty"} ${bad ? "bad" : ""}" data-slot="${esc(s.slot)}" data-sku="${esc(s.sku)}" data-filled="${s.part ? 1 : 0}" cx="${X(s.x)}" cy="${Y(s.y)}" r="${slotR}"><title>${esc(s.slot)}: ${esc(s.sku)} ${s.part ? "holds " + esc(s.part) : "empty"} ${esc(s.issue)}</title></circle>`;
  }
  for (const p of d.parts) {
    svg += `<circle class="part ${p.place}" data-part="${esc(p.name)}" data-sku="${esc(p.sku)}" data-place="${p.place}" cx="${X(p.x)}" cy="${Y(p.y)}" r="${Math.max(3, Math.min(p.hx ?? 0.03, p.hy ?? 0.03) * scale)}" fill="${skuColour(p.sku)}"><title>${esc(p.name)} (${esc(p.sku)}): ${p.place}</title></circle>`;
  }
  if (d.robot) {
    const rx = X(d.robot.x), ry = Y(d.robot.y);
    svg += `<g class="robot" data-at="${esc(d.robot.at)}"><polygon class="robot" points="${rx},${ry - 18} ${rx - 13},${ry + 12} ${rx + 13},${ry + 12}"><title>robot: ${esc(d.robot.action)} ${esc(d.robot.at)}</title></polygon></g>`;
  }
  const skus = [...new Set(d.parts.map((p) => p.sku))];
  const legend = skus.map((s) => `<span><span class="swatch" style="background:${skuColour(s)}"></span>${esc(s)}</span>`).join("");
  const source = d.bound ? `bound to this cell in kb-store` : `assumed: no workstation in kb-store is bound to this cell; this one best matches what it said`;
  const robot = d.robot ? `<p><span class="swatch" style="background:#ff6d00"></span>robot: <b>${esc(d.robot.action || "idle")}</b>${d.robot.at ? " at " + esc(d.robot.at) : ""}${d.robot.held ? ", holding " + esc(d.robot.held) : ""}</p>` : "";
  return `<svg class="drawing" id="drawing" viewBox="0 0 ${W} ${H}" width="${W}" height="${H}">${svg}</svg>
    ${robot}<div class="legend small">${legend} <span class="muted">${esc(d.document)} v${d.version} (${source}). Derived, since the bus publishes neither pose: the robot at the object its current action addresses, the kit tray at the centre of what it was put on.</span></div>`;
}

function eventRows(events, withCell) {
  return events.map((e) => `<tr class="${e.highlight}" data-phase="${e.phase}"><td class="small">${clock(e.at_ms)}</td>${withCell ? `<td><a href="/cell/${encodeURIComponent(e.cell)}">${esc(e.cell)}</a></td>` : ""}
    <td>${esc(e.order_id)}#${e.kit_index}</td><td>${e.step}</td><td>${esc(e.action)} <span class="small muted">${esc(e.args.join(" "))}</span></td>
    <td class="${e.phase === "failed" ? "fail" : ""}">${e.phase}</td>
    <td>${esc(e.failure)}${e.failed_predicates.length ? `<div class="small">${e.failed_predicates.map(esc).join("<br>")}</div>` : ""}
    ${e.recovery ? `<div class="small"><b>recovery</b>: ${esc(e.recovery.cause)}, ${esc(e.recovery.strategy)} #${e.recovery.attempt}${e.recovery.succeeded ? " ok" : ""} ${esc(e.recovery.part)} ${esc(e.recovery.detail)}</div>` : ""}</td></tr>`).join("");
}

function renderCell(v, now) {
  if (!v.known) return `<h2>Cell ${esc(v.cell)}</h2><p class="muted">Nothing heard of this cell yet.</p>`;
  const r = v.row;
  const k = v.last_kit;
  const report = k ? `<p>${esc(k.kit)} ${k.verified ? `<span class="ok">verified</span>` : ""} ${esc(k.reason)}; ${k.actions_verified} actions verified, ${k.recoveries} recoveries</p>
    <table id="slot-report"><thead><tr><th>slot</th><th>sku</th><th>part</th><th>issue</th><th>offset</th></tr></thead><tbody>
    ${k.slots.map((s) => `<tr class="${s.issue === "ok" ? "" : "failure"}"><td>${esc(s.slot)}</td><td>${esc(s.sku)}</td><td>${esc(s.part) || "-"}</td><td class="${s.issue === "ok" ? "ok" : "fail"}">${esc(s.issue)}</td><td>${s.offset_m < 0 ? "-" : (s.offset_m * 1000).toFixed(1) + " mm"}</td></tr>`).join("")}</tbody></table>` : `<p class="muted">No kit finished yet.</p>`;
  return `<h2>Cell ${esc(v.cell)} ${liveness(r)} ${health(r)}</h2>
    <p>state <b>${esc(r.state)}</b>; kit ${esc(r.kit) || "-"}; action ${esc(r.action) || "-"}; last verification ${verification(r)};
    recoveries ${r.recoveries}; kits built <b id="cell-kits-built">${r.kits_built}</b>; stock ${stock(r)}; skills ${skills(r)}; last update ${ago(r.last_heard_ms, now)}</p>
    ${drawing(v.drawing)}<h3>Last kit's verification, slot by slot</h3>${report}
    <h3>Event log (newest first; failures red, recoveries amber)</h3>
    <table id="events"><thead><tr><th>at</th><th>kit</th><th>step</th><th>action</th><th>phase</th><th>why</th></tr></thead><tbody>${eventRows(v.events, false)}</tbody></table>`;
}

const KIT_STATES = ["all", "queued", "assigned", "building", "built", "blocked", "failed", "cancelled"];

function renderOrders(v, now) {
  if (!v.answered) return `<h2>Orders</h2><p class="muted">No answer from the orchestrator yet.</p>`;
  const state = current.params.get("state") || "all";
  const counts = KIT_STATES.slice(1).map((s) => `<span>${s} <b>${v.counts[s] || 0}</b></span>`).join("");
  const rows = v.rows.map((k) => `<tr data-state="${k.state}" class="${k.state === "failed" || k.state === "blocked" ? "failure" : ""}">
    <td>${esc(k.order_id)}</td><td>${k.kit_index}</td><td>${esc(k.design)}</td><td>${k.priority}</td><td><b>${k.state}</b>${k.queue_position ? ` <span class="small">#${k.queue_position} in ${k.state === "queued" ? "the queue" : esc(k.cell) + "'s queue"}</span>` : ""}</td>
    <td>${k.cell ? `<a href="/cell/${encodeURIComponent(k.cell)}">${esc(k.cell)}</a>` : "-"}</td><td>${k.attempts}</td>
    <td class="small">${clock(k.started_ms)}</td><td class="small">${clock(k.finished_ms)}</td><td class="small">${k.due_ms ? clock(k.due_ms) : "-"}</td>
    <td class="${k.late_ms ? "fail" : ""}">${k.late_ms ? "late " + span(k.late_ms) : k.due_ms ? "on time" : "-"}</td>
    <td>${esc(k.reason)}${Object.keys(k.missing).length ? ` <span class="small">missing ${esc(JSON.stringify(k.missing))}</span>` : ""}</td></tr>`).join("");
  return `<h2>Orders</h2><div class="totals">orders <b>${v.orders}</b> ${counts} <span class="small muted">listed ${ago(v.listed_at_ms, now)}</span></div>
    <div class="filters">state <select id="state-filter" onchange="setParam('state', this.value === 'all' ? '' : this.value)">
    ${KIT_STATES.map((s) => `<option ${s === state ? "selected" : ""}>${s}</option>`).join("")}</select></div>
    ${pager(v.paging)}
    <table id="kits"><thead><tr><th>order</th><th>kit</th><th>design</th><th>priority</th><th>state</th><th>cell</th><th>attempts</th><th>started</th><th>finished</th><th>due</th><th>lateness</th><th>reason</th></tr></thead>
    <tbody>${rows || `<tr><td colspan="12" class="muted">no kit</td></tr>`}</tbody></table>`;
}

function renderSkills(v) {
  const list = v.skills.map((s) => {
    const versions = s.versions.map((d, i) => `<tr><td>v${d.version}</td><td>${esc(d.origin)}</td><td>${esc(d.signer) || "-"}</td><td class="small">${new Date(d.pushed_at_ms).toLocaleString()}</td><td><code>${esc(d.content_hash.slice(0, 12))}</code></td><td>${d.lines} lines</td>
      <td>${d.version > 1 ? `<a href="#" onclick="showDiff('${esc(s.name)}', ${d.version}); return false">diff v${d.version - 1}→v${d.version}</a>` : ""}</td></tr>`).join("");
    const cells = Object.entries(s.cells).map(([c, x]) => `<span class="cell-version" data-cell="${esc(c)}" data-version="${x.version ?? ""}">${esc(c)}: ${x.version ? "v" + x.version : "<span class='muted'>not run</span>"}</span>`).join(" · ");
    return `<div class="skill-doc" data-skill="${esc(s.name)}"><h3>${esc(s.name)}</h3><div class="small">runs on: ${cells || "-"}</div>
      <table><thead><tr><th>version</th><th>pushed by</th><th>signed by</th><th>when</th><th>hash</th><th>size</th><th></th></tr></thead><tbody>${versions}</tbody></table></div>`;
  }).join("");
  const d = v.diff;
  const diff = d ? `<h3>${esc(d.skill)}: v${d.from} → v${d.to}</h3><pre class="diff" id="diff">${d.lines.map((l) => l.op === "=" ? esc(" " + l.text) + "\n" : `<span class="${l.op === "+" ? "add" : "del"}">${esc(l.op + l.text)}</span>`).join("")}</pre>` : "";
  return `<h2>Skills</h2>${diff}${list || `<p class="muted">No skill document from kb-store yet.</p>`}`;
}

const PHASES = ["all", "precondition", "execute", "effect", "done", "failed", "rebind"];

function renderEvents(v) {
  const p = current.params;
  const cellOptions = ["", ...v.cells].map((c) => `<option value="${esc(c)}" ${c === (p.get("cell") || "") ? "selected" : ""}>${esc(c) || "every cell"}</option>`).join("");
  return `<h2>Events</h2><div class="filters">
    <select onchange="setParam('cell', this.value)">${cellOptions}</select>
    <select onchange="setParam('state', this.value === 'all' ? '' : this.value)">${PHASES.map((s) => `<option ${s === (p.get("state") || "all") ? "selected" : ""}>${s}</option>`).join("")}</select>
    <input id="q" placeholder="action, part, reason…" value="${esc(p.get("q") || "")}" onchange="setParam('q', this.value)">
    <label><input type="checkbox" ${p.get("problems") ? "checked" : ""} onchange="setParam('problems', this.checked ? 'true' : '')"> failures and recoveries only</label>
    <span class="small muted">${v.kept} kept${v.dropped ? `, ${v.dropped} dropped under load` : ""}; newest ${v.events.length} shown</span></div>
    <table id="events"><thead><tr><th>at</th><th>cell</th><th>kit</th><th>step</th><th>action</th><th>phase</th><th>why</th></tr></thead><tbody>${eventRows(v.events, true)}</tbody></table>`;
}

function render(snapshot) {
  document.getElementById("fleet-name").textContent = "fleet " + snapshot.fleet;
  const v = snapshot.view, now = snapshot.now_ms;
  // Typing in the filter box must not be interrupted by a redraw.
  const focused = document.activeElement && document.activeElement.id === "q";
  if (focused) return;
  const html = { fleet: renderFleet, cell: renderCell, orders: renderOrders, skills: renderSkills, events: renderEvents }[v.kind](v, now);
  app.innerHTML = html;
  if (v.designs) fillDesigns(v.designs);
  app.dataset.updatedAt = String(now);
  app.dataset.view = v.kind;
}

// The write side: present only when the server rendered #write (an operator's console).
const writeBox = document.getElementById("write");

function fillDesigns(designs) {
  const list = document.getElementById("designs");
  if (!list || list.dataset.known === designs.join(",")) return;
  list.dataset.known = designs.join(",");
  list.innerHTML = designs.map((d) => `<option value="${esc(d)}">`).join("");
}

async function post(path, body) {
  const response = await fetch(path, {
    method: "POST",
    headers: { "Content-Type": "application/json", "X-Kitfleet-Token": writeBox.dataset.token },
    body: JSON.stringify(body),
  });
  let reply;
  try { reply = await response.json(); } catch (e) { reply = { ok: false, error: `HTTP ${response.status}` }; }
  return reply;
}

async function submitOrder(form) {
  const out = document.getElementById("order-result");
  out.textContent = "submitting…";
  const r = await post("/api/orders", { design: form.design.value.trim(), quantity: Number(form.quantity.value), priority: form.priority.value });
  out.className = r.ok ? "small ok" : "small fail";
  out.textContent = r.ok ? `order ${r.order_id} submitted` : r.error;
}

function loadSkillFile(input) {
  const file = input.files && input.files[0];
  if (!file) return;
  const form = input.form;
  if (!form.name.value) form.name.value = file.name;
  file.text().then((text) => { form.xml.value = text; });
}

async function pushSkill(form) {
  const out = document.getElementById("skill-result");
  out.textContent = "pushing…";
  const r = await post("/api/skills", { name: form.name.value.trim(), xml: form.xml.value });
  out.className = r.ok ? "small ok" : "small fail";
  if (r.ok) out.textContent = r.accepted.map((s) => `accepted: ${s.name} v${s.version} ${s.content_hash.slice(0, 12)}`).join("\n");
  else out.textContent = [r.error, ...(r.rejected || []).map((e) => `${e.file}:${e.line}:${e.column}: ${e.message}`)].join("\n");
}

if (writeBox) {
  const badge = document.querySelector(".readonly");
  if (badge) {
    badge.textContent = writeBox.dataset.operator;
    badge.title = "This console submits orders and pushes skills as this operator";
    badge.className = "operator";
  }
}

function connect() {
  if (source) source.close();
  if (writeBox) for (const s of writeBox.querySelectorAll("[data-view]")) s.hidden = s.dataset.view !== current.view;
  for (const a of document.querySelectorAll("[data-nav]")) a.classList.toggle("here", a.dataset.nav === current.view);
  const query = current.params.toString();
  source = new EventSource("/api/stream?" + query);
  source.onopen = () => { link.textContent = "live"; link.className = "link live"; };
  source.onerror = () => { link.textContent = "reconnecting…"; link.className = "link down"; };
  source.onmessage = (e) => render(JSON.parse(e.data));
}

// The server put this page's first snapshot in the page itself: draw it before anything loads.
const first = document.getElementById("first");
if (first) render(JSON.parse(first.textContent));
connect();
