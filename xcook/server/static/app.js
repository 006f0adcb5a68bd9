// xcook study page: the protocol's screens, the game on a canvas, the explanation panel.
"use strict";
const $ = (id) => document.getElementById(id);
let token = sessionStorage.getItem("xcook-token");
let seq = Number(sessionStorage.getItem("xcook-seq") || 0);
let ws = null, map = null, lastState = null, kind = null, study = null, me = null;
let history = [];  // the last few explanations, newest first
const CELL = 64;  // canvas pixels per cell (CSS scales the canvas down to a small screen)
const COLORS = { human: "#2563eb", robot: "#ea7a0c" };
const PLATFORM_KEYS = ["PROLIFIC_PID", "STUDY_ID", "SESSION_ID", "workerId", "assignmentId", "hitId"];
const TOUCH = matchMedia("(pointer: coarse)").matches;
const icons = {};  // object type -> its loaded picture

function show(id) {
  for (const s of document.querySelectorAll(".screen")) s.hidden = s.id !== id;
  $("error").textContent = "";
  window.scrollTo(0, 0);
}
function fail(msg) { $("error").textContent = msg; }
function note(id, text) { $(id).textContent = text; $(id).hidden = !text; }
function esc(t) { return String(t ?? "").replace(/[&<>"]/g, (ch) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[ch]); }

async function api(method, path, body) {
  const headers = { "Content-Type": "application/json" };
  if (token) headers.Authorization = "Bearer " + token;
  const r = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const data = await r.json().catch(() => ({}));
  if (!r.ok) throw new Error(typeof data.detail === "string" ? data.detail : JSON.stringify(data.detail || r.status));
  return data;
}

function recruitment() {  // the platform's ids in the study's URL
  const q = new URLSearchParams(location.search), out = {};
  for (const k of PLATFORM_KEYS) if (q.get(k)) out[k] = q.get(k);
  return out;
}
function viewport() { return `${Math.round(innerWidth)}x${Math.round(innerHeight)}`; }

// MTurk's ExternalQuestion: the HIT's URL has the assignment and where to post it back when done
const MTURK = ["https://www.mturk.com", "https://workersandbox.mturk.com"];
for (const k of ["assignmentId", "turkSubmitTo"]) {  // kept for a reload that loses the URL's query
  const v = new URLSearchParams(location.search).get(k);
  if (v) sessionStorage.setItem("xcook-" + k, v);
}

function mturkSubmit(el, code) {  // the form MTurk completes the assignment with (posted after 4 s, or clicked)
  const assignment = sessionStorage.getItem("xcook-assignmentId");
  if (!assignment || assignment === "ASSIGNMENT_ID_NOT_AVAILABLE") return false;  // a preview: nothing to submit
  const to = MTURK.includes(sessionStorage.getItem("xcook-turkSubmitTo")) ? sessionStorage.getItem("xcook-turkSubmitTo") : MTURK[0];
  el.innerHTML += `<form id="mturk-submit" method="POST" action="${esc(to)}/mturk/externalSubmit">
      <input type="hidden" name="assignmentId" value="${esc(assignment)}"><input type="hidden" name="code" value="${esc(code)}">
      <p><button class="return" type="submit">Submit the HIT on MTurk</button> <span class="muted">(submitted for you in a few seconds)</span></p></form>`;
  setTimeout(() => { $("mturk-submit").submit(); }, 4000);
  return true;
}

function ending(section, info) {  // the platform's code, and where to go with it
  const el = document.querySelector(`#${section} .ending`);
  if (!el) return;
  el.innerHTML = info.code ? `<p>Your code: <b class="code">${esc(info.code)}</b></p>` : "";
  if (study.platform === "mturk" && info.code && section !== "declined" && mturkSubmit(el, info.code)) return;
  if (info.redirect) {
    el.innerHTML += `<p><a class="return" href="${esc(info.redirect)}">Return to ${esc(study.platform === "mturk" ? "MTurk" : "Prolific")}</a>
      <span class="muted">(you are taken there in a few seconds)</span></p>`;
    setTimeout(() => { location.href = info.redirect; }, 4000);
  }
}

async function loadStudy() {
  study = await api("GET", "/api/study");
  document.title = study.title;
  for (const h of document.querySelectorAll(".title")) h.textContent = study.title;
  const c = study.consent;
  $("consent-text").innerHTML = [c.text, c.withdrawal, c.retention, c.researcher, c.ethics]
    .filter((t) => t).map((t) => `<p>${esc(t)}</p>`).join("");
  $("train-time").textContent = study.training_time;
  document.body.classList.toggle("touch", TOUCH);
  await Promise.all(study.icons.map((t) => new Promise((done) => {
    const img = new Image();
    img.onload = () => { icons[t] = img; done(); };
    img.onerror = done;
    img.src = `/static/icon-${t}.svg`;
  })));
  const robots = study.agents.filter((a) => a.kind === "robot").map((a) => a.name);
  if (robots.length > 1) $("robots").innerHTML = `the robots (${robots.map(esc).join(", ")}) are <b class="robot">orange</b>; each says its name when it explains`;
}

async function route() {
  if (!study) await loadStudy();
  if (!token) return show(study.keyboard_required && TOUCH ? "keyboard" : "consent");
  me = await api("GET", "/api/me");
  $("tries").textContent = me.tries_left;
  $("training-text").hidden = study.tries === 0;
  if (me.playing) return connect();
  if (me.phase === "instructions" || me.phase === "training") return show("instructions");
  if (me.phase === "main") { await example(); return show("intro"); }
  if (me.phase === "survey") { survey(); return show("survey"); }
  if (me.phase === "excluded" && me.quiz_needed) $("excluded-why").textContent = "The questions about the instructions were not answered right, so the study ends here. Thank you for your time.";
  show(me.phase);  // done, excluded, dropped
  ending(me.phase, me);
}

async function consent(yes) {
  if (yes && !$("agree").checked) return fail("Please tick the box to agree first.");
  try {
    const r = await api("POST", "/api/consent", { consent: yes, recruitment: recruitment(), viewport: viewport() });
    if (!yes) { show("declined"); return ending("declined", r); }
    token = r.token; sessionStorage.setItem("xcook-token", token);
    await route();
    if (r.resumed) note("note", "Welcome back: you continue where you left off.");
  } catch (e) { fail(e.message); }
}
$("consent-go").onclick = () => consent(true);
$("consent-no").onclick = () => consent(false);
$("train-go").onclick = async () => {
  if (me && me.quiz_needed) { quiz(); return show("quiz"); }
  if (study.tries === 0) { await example(); return show("intro"); }
  start("training");
};
$("main-go").onclick = () => start("main");

async function start(k) {
  try { await api("POST", "/api/game", { kind: k }); connect(); } catch (e) { fail(e.message); }
}

async function example() {
  const ex = await api("GET", "/api/example");
  if (ex.text) panel($("example"), ex, false); else $("example").textContent = "(no example for this kitchen)";
}

// -- the comprehension quiz ------------------------------------------------------------------

function choices(name, options, type = "radio") {
  return options.map((o) => `<label class="choice"><input type="${type}" name="${esc(name)}" value="${esc(o)}" required> ${esc(o)}</label>`).join("");
}

function quiz() {
  $("quiz-left").textContent = me.quiz_attempts_left > 1 ? `You have ${me.quiz_attempts_left} tries.` : "This is your last try.";
  $("quiz-questions").innerHTML = study.quiz.map((q, i) =>
    `<fieldset class="question"><legend>${i + 1}. ${esc(q.text)}</legend>${choices("q-" + q.id, q.options)}</fieldset>`).join("");
}

$("quiz-form").onsubmit = async (e) => {
  e.preventDefault();
  const answers = {};
  for (const q of study.quiz) {
    const picked = document.querySelector(`input[name="q-${q.id}"]:checked`);
    if (picked) answers[q.id] = picked.value;
  }
  try {
    const r = await api("POST", "/api/quiz", { answers });
    if (r.phase === "excluded") return route();
    me = await api("GET", "/api/me");
    if (r.passed) {
      note("note", "All answers are right. Now the training.");
      if (study.tries === 0) { await example(); return show("intro"); }
      return start("training");
    }
    note("note", `${r.wrong} of your answers ${r.wrong === 1 ? "is" : "are"} not right. Please read the instructions again; then answer once more (${r.attempts_left} ${r.attempts_left === 1 ? "try" : "tries"} left).`);
    show("instructions");
  } catch (err) { fail(err.message); }
};

// -- the game ----------------------------------------------------------------------------------

let pinged = 0, rtt = null;
function connect() {
  const proto = location.protocol === "https:" ? "wss" : "ws";
  ws = new WebSocket(`${proto}://${location.host}/api/ws?token=${encodeURIComponent(token)}`);
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === "start") { map = m; kind = m.kind; setup(); }
    else if (m.type === "state") { lastState = m; draw(); }
    else if (m.type === "explanation") { history.unshift(m); history.length = Math.min(history.length, 3); shown(); }
    else if (m.type === "pong") rtt = performance.now() - pinged;
    else if (m.type === "error") fail(m.reason);
    else if (m.type === "end") finished(m);
  };
  ws.onclose = () => { if (lastState && !$("game").hidden) $("status").textContent = "Disconnected - reload the page to resume."; };
}
setInterval(() => {  // the round trip, measured for the researcher (the next ping carries the last one)
  if (!ws || ws.readyState !== WebSocket.OPEN) return;
  const body = { type: "ping" };
  if (rtt !== null) body.rtt = Math.round(rtt * 10) / 10;
  pinged = performance.now();
  ws.send(JSON.stringify(body));
}, 2000);

function setup() {
  show("game");
  const c = $("kitchen");
  c.width = Math.max(...map.rows.map((r) => r.length)) * CELL;
  c.height = map.rows.length * CELL;
  c.focus();
  $("pad").hidden = !(TOUCH || innerWidth < 700);
  $("status").textContent = kind === "training" ? "Training: finish one step of the recipe alone." : "";
  history = [];
  $("explanation").hidden = kind === "training";
  $("explanation").innerHTML = '<p class="muted">No explanation yet.</p>';
  legend();
}

function send(move, interact, action = null) {
  if (!ws || ws.readyState !== WebSocket.OPEN) return;
  seq += 1; sessionStorage.setItem("xcook-seq", seq);
  ws.send(JSON.stringify({ type: "input", seq, move, interact, action }));
}

const KEYS = { ArrowUp: "up", ArrowDown: "down", ArrowLeft: "left", ArrowRight: "right" };
document.addEventListener("keydown", (e) => {
  if ($("game").hidden) return;
  if (e.key in KEYS) { send(KEYS[e.key], false); e.preventDefault(); }
  else if (e.key === " ") { if (!e.repeat) send(null, true); e.preventDefault(); }
  else if (/^[1-9]$/.test(e.key) && !e.repeat) {  // one of the actions possible here, as listed
    const o = lastState && (lastState.options || [])[Number(e.key) - 1];
    if (o) { send(null, false, o.id); e.preventDefault(); }
  }
});

// the touch pad: a press moves one step; holding an arrow walks on (as a held key repeats)
let held = null;
for (const b of document.querySelectorAll("#pad button")) {
  b.addEventListener("pointerdown", (e) => {
    e.preventDefault();
    if (b.dataset.act) return send(null, true);
    send(b.dataset.move, false);
    clearInterval(held);
    held = setInterval(() => send(b.dataset.move, false), 150);
  });
  for (const ev of ["pointerup", "pointerleave", "pointercancel"]) b.addEventListener(ev, () => clearInterval(held));
}
$("options").addEventListener("click", (e) => {
  const b = e.target.closest("button[data-action]");
  if (b) send(null, false, b.dataset.action);
});

function parts(atom) { return atom.replace(/[()]/g, "").split(/\s+/); }

// An object's state, drawn on its picture, from the predicate's name (any spec's words).
function category(pred) {
  if (/^(has-|fill|full)/.test(pred)) return "filled";
  if (/slice|chop|cut|dice|grate/.test(pred)) return "sliced";
  if (/cook|grill|fry|bake|boil|roast|simmer|toast/.test(pred)) return "cooked";
  if (/serve|deliver/.test(pred)) return "served";
  return null;
}
const MARKS = { sliced: "sliced / chopped", cooked: "cooked", filled: "filled", served: "served" };

function looks(fluents) {  // object -> {at, states: Set}; objects inside another are drawn in it
  const out = {}, stations = new Set(map.stations.map((s) => s.name));
  const of = (o) => (out[o] = out[o] || { at: null, states: new Set(), inside: false });
  for (const f of fluents) {
    const p = parts(f), pred = p[0];
    if (pred === "at" && p.length === 3 && p[1] in map.objects) of(p[1]).at = p[2];
    else if (p.length === 2 && p[1] in map.objects) {
      const m = pred.match(/^(?:in|on)-(.+)$/);
      if (m && stations.has(m[1])) { of(p[1]).at = m[1]; of(p[1]).states.add("inside"); }
      const c = category(pred);
      if (c) of(p[1]).states.add(c);
    } else if (p.length === 3 && p[1] in map.objects && p[2] in map.objects && !/^holding/.test(pred)) {
      const [container, content] = /^(has|fill)/.test(pred) ? [p[1], p[2]] : [p[2], p[1]];
      of(container).states.add("filled"); of(content).inside = true;
    }
  }
  return out;
}

function drawIcon(g, type, states, x, y, size) {
  const img = icons[type] || icons.thing;
  g.save();
  if (states.has("cooked")) g.filter = "sepia(0.9) saturate(1.6) brightness(0.75)";
  if (img) g.drawImage(img, x, y, size, size);
  g.filter = "none";
  if (!icons[type]) {  // no picture of its own: its type's first letter
    g.fillStyle = "#111"; g.font = `bold ${Math.round(size * 0.5)}px sans-serif`; g.textAlign = "center";
    g.fillText((type || "?")[0].toUpperCase(), x + size / 2, y + size * 0.68);
  }
  if (states.has("sliced")) {  // cut lines
    g.strokeStyle = "#fff"; g.lineWidth = Math.max(1.5, size / 12);
    for (const k of [0.35, 0.6]) { g.beginPath(); g.moveTo(x + size * k, y + size * 0.2); g.lineTo(x + size * (k - 0.15), y + size * 0.85); g.stroke(); }
  }
  if (states.has("filled")) {  // a full mark: a green drop at the top right
    g.fillStyle = "#16a34a"; g.beginPath(); g.arc(x + size * 0.8, y + size * 0.22, size * 0.17, 0, 2 * Math.PI); g.fill();
  }
  if (states.has("served")) {
    g.strokeStyle = "#15803d"; g.lineWidth = Math.max(2, size / 9);
    g.beginPath(); g.moveTo(x + size * 0.2, y + size * 0.55); g.lineTo(x + size * 0.42, y + size * 0.78); g.lineTo(x + size * 0.85, y + size * 0.25); g.stroke();
  }
  g.restore();
}

function legend() {
  const types = [...new Set(Object.values(map.objects))].sort();
  const sample = {};  // each state drawn on a type that takes it in this kitchen
  for (const f of Object.keys(map.words || {})) {
    const p = parts(f), c = category(p[0]);
    if (c && p[1] in map.objects && !(c in sample)) sample[c] = map.objects[p[1]];
  }
  const item = (label, paint) => {
    const c = document.createElement("canvas");
    c.width = c.height = 28;
    paint(c.getContext("2d"));
    const span = document.createElement("span");
    span.className = "item";
    span.append(c, document.createTextNode(label));
    return span;
  };
  const el = $("legend");
  el.innerHTML = "";
  el.append(item("you", (g) => body(g, 14, 14, 11, COLORS.human)));
  if (kind !== "training") el.append(item(map.agents.filter((a) => a.kind === "robot").length > 1 ? "robots" : "the robot", (g) => body(g, 14, 14, 11, COLORS.robot)));
  for (const t of types) el.append(item(t, (g) => drawIcon(g, t, new Set(), 2, 2, 24)));
  for (const c of Object.keys(MARKS)) if (c in sample) el.append(item(MARKS[c], (g) => drawIcon(g, sample[c], new Set([c]), 2, 2, 24)));
}

function body(g, x, y, r, color) {
  g.fillStyle = color; g.beginPath(); g.arc(x, y, r, 0, 2 * Math.PI); g.fill();
}

function draw() {
  const c = $("kitchen"), g = c.getContext("2d"), s = lastState;
  const stationAt = {};
  for (const st of map.stations) for (const [r, col] of st.cells) stationAt[r + "," + col] = st;
  map.rows.forEach((row, r) => [...row].forEach((ch, col) => {
    const st = stationAt[r + "," + col];
    g.fillStyle = st ? "#fde68a" : ("X#".includes(ch) ? "#9ca3af" : "#f9fafb");
    g.fillRect(col * CELL, r * CELL, CELL, CELL);
    g.strokeStyle = "#e5e7eb"; g.strokeRect(col * CELL, r * CELL, CELL, CELL);
  }));
  const look = looks(s.fluents);
  const byStation = {};
  for (const [o, l] of Object.entries(look)) if (l.at && !l.inside) (byStation[l.at] = byStation[l.at] || []).push(o);
  for (const st of map.stations) {  // every object at a station, spread over its cells; "+N" beyond room
    const objs = (byStation[st.name] || []).sort();
    const per = 4, room = st.cells.length * per;
    st.cells.forEach(([r, col], i) => {
      const here = objs.slice(i * per, (i + 1) * per);
      const extra = i === st.cells.length - 1 && objs.length > room ? objs.length - room + 1 : 0;
      const size = CELL * 0.42, gap = CELL * 0.46;
      here.slice(0, extra ? per - 1 : per).forEach((o, k) =>
        drawIcon(g, map.objects[o], look[o].states, col * CELL + 4 + (k % 2) * gap, r * CELL + 3 + Math.floor(k / 2) * gap, size));
      if (extra) { g.fillStyle = "#111"; g.font = "bold 16px sans-serif"; g.fillText(`+${extra}`, col * CELL + 4 + gap, r * CELL + 3 + gap + size * 0.75); }
    });
    const [r0, c0] = st.cells[0];
    g.fillStyle = "#78350f"; g.font = "11px sans-serif"; g.fillText(st.label || st.name, c0 * CELL + 2, r0 * CELL + CELL - 3);
  }
  const here = {};  // agents may share a cell: each one after the first there is drawn a little lower right
  for (const [name, a] of Object.entries(s.agents)) {
    const agent = map.agents.find((x) => x.name === name), mine = name === map.you;
    if (kind === "training" && !mine) continue;  // alone in the training: the others are not drawn
    const cell = a.pos.map(Math.round).join(","), k = (here[cell] = (here[cell] || 0) + 1) - 1;
    const r = a.pos[0] + k * 0.22, col = a.pos[1] + k * 0.22, x = col * CELL + CELL / 2, y = r * CELL + CELL / 2;
    body(g, x, y, CELL * 0.36, COLORS[agent && agent.kind] || "#444");
    g.fillStyle = "#fff"; g.font = "bold 12px sans-serif"; g.textAlign = "center";
    g.fillText(mine ? "you" : name, x, y - CELL * 0.12);
    g.textAlign = "start";
    const hold = CELL * 0.46;  // the held object, in its hands (in front of its body)
    if (a.held) drawIcon(g, map.objects[a.held], (look[a.held] || { states: new Set() }).states, x - hold / 2, y - hold * 0.1, hold);
  }
  const done = new Set(s.orders_done);
  $("orders").innerHTML = "Orders: " + map.orders.map((o) =>
    `<span class="order${done.has(o.id) ? " done" : ""}">${esc(o.label)}</span>`).join("");
  const left = Math.max(0, map.time_limit - s.t);
  $("timer").textContent = `time left ${Math.floor(left / 60)}:${String(Math.floor(left % 60)).padStart(2, "0")}`;
  const opts = s.options || [];
  $("options").innerHTML = opts.length > 1 ? "Here: " + opts.slice(0, 9).map((o, i) =>
    `<button class="option" data-action="${esc(o.id)}"><kbd>${i + 1}</kbd> ${esc(o.label)}</button>`).join(" ") : "";
  const waits = s.waiting || [];
  $("waiting").hidden = !waits.length;
  $("waiting").textContent = waits.length ? "Waiting for " + waits.map((w) =>
    `${w.who ? w.who + ": " : ""}${w.label} (${Math.ceil(w.left)} s left)`).join("; ") : "";
  const words = map.words || {};  // what holds, in words (where things are is on the map)
  const away = new Set(kind === "training" ? map.agents.map((a) => a.name).filter((n) => n !== map.you) : []);
  $("fluents").innerHTML = s.fluents.filter((f) => !f.startsWith("(at ") && !parts(f).some((x) => away.has(x))).map((f) => `<span class="fl">${esc(words[f] || f)}</span>`).join(" ");
}

// The explanation panel (Fig. 5b): who said it and when, the text, both agents' goals and next actions,
// what the human's expected action needs and changes - all in words. The last few stay, the newest on top.
function clock(t) { return `${Math.round(t)} s into the task`; }

function panel(el, m, fresh = true) {
  const before = m.before || [], add = new Set(m.after_add || []), del = new Set(m.after_delete || []);
  const after = before.filter((f) => !del.has(f)).concat([...add].filter((f) => !before.includes(f)));
  const say = (f) => esc((m.words || {})[f] || f);
  const fl = (list, mark) => list.map((f) => `<li class="${mark(f)}">${say(f)}</li>`).join("") || '<li class="muted">-</li>';
  el.innerHTML = `<div class="expl${fresh ? " new" : ""}">
    <p class="when">${esc(m.speaker || "the robot")}, ${clock(m.t || 0)}${fresh ? ' <span class="badge">new</span>' : ""}</p>
    <p class="text">${esc(m.text)}</p>
    <h3>The robot will do</h3><p>${esc(m.robot_goal || "-")}<br><span class="muted">next: ${esc(m.robot_action || "-")}</span></p>
    <h3>You should do</h3><p>${esc(m.human_goal || "-")}<br><span class="muted">next: ${esc(m.human_action || "-")}</span></p>
    <h3>Before your next step</h3><ul>${fl(before, (f) => (del.has(f) ? "del" : ""))}</ul>
    <h3>After it</h3><ul>${fl(after, (f) => (add.has(f) ? "add" : ""))}</ul>
    <p class="muted small">red: no longer so after your step; green: so only after it</p></div>`;
}

function shown() {
  const el = $("explanation");
  el.innerHTML = "";
  history.forEach((m, i) => {
    const box = document.createElement("div");
    if (i === 0) panel(box, m, true);
    else box.innerHTML = `<div class="expl old"><p class="when">${esc(m.speaker || "the robot")}, ${clock(m.t || 0)}</p><p class="text">${esc(m.text)}</p></div>`;
    el.appendChild(box);
  });
}

async function finished(m) {
  ws.close(); ws = null;
  me = await api("GET", "/api/me");
  if (m.kind === "training") {
    if (m.success) { await example(); note("intro-note", "Training done! Well played."); return show("intro"); }
    if (m.phase === "excluded") return route();
    $("tries").textContent = me.tries_left;
    show("instructions");
    return note("note", `Not yet: ${m.reason}. Tries left: ${me.tries_left}. Read the instructions again and try once more.`);
  }
  survey();
  show("survey");
}

// -- the survey: the items asked under the participant's condition, the checks among them ----

function survey() {
  const items = me.survey.slice(), out = [];
  const likert = (name, text) => `<fieldset class="likert" data-name="${esc(name)}"><legend>${esc(text)}</legend>${
    [1, 2, 3, 4, 5, 6, 7].map((v) => `<label><input type="radio" name="${esc(name)}" value="${v}" required> ${v}</label>`).join("")}</fieldset>`;
  const lik = items.filter((i) => i.kind === "likert");
  if (me.attention) lik.splice(Math.min(2, lik.length), 0, { id: "attention", text: me.attention, kind: "likert" });
  for (const i of lik) out.push(likert(i.id, i.text));
  if (me.manipulation) out.push(`<fieldset class="question" data-name="manipulation"><legend>${esc(me.manipulation.text)}</legend>${choices("manipulation", me.manipulation.options)}</fieldset>`);
  for (const i of items.filter((x) => x.kind !== "likert")) {
    const req = i.required ? " required" : "";
    if (i.kind === "number") out.push(`<p><label>${esc(i.text)} <input type="number" name="${esc(i.id)}" min="${i.low}" max="${i.high}"${req}></label></p>`);
    else if (i.kind === "choice") out.push(`<p><label>${esc(i.text)} <select name="${esc(i.id)}"${req}><option value=""></option>${i.options.map((o) => `<option>${esc(o)}</option>`).join("")}</select></label></p>`);
    else out.push(`<p><label>${esc(i.text)}<br><textarea name="${esc(i.id)}" maxlength="2000" rows="3"${req}></textarea></label></p>`);
  }
  $("survey-items").innerHTML = out.join("");
}

$("survey-form").onsubmit = async (e) => {
  e.preventDefault();
  const numbers = new Set([...me.survey.filter((i) => i.kind === "likert" || i.kind === "number").map((i) => i.id), "attention"]);
  const body = {};
  for (const [k, v] of new FormData(e.target).entries()) if (v !== "") body[k] = numbers.has(k) ? Number(v) : v;
  try {
    const r = await api("POST", "/api/survey", body);
    show("done"); ending("done", r);
  } catch (err) { fail(err.message); }
};

route().catch((e) => fail(e.message));
