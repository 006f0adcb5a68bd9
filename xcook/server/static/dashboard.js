// The researcher's dashboard: /api/admin/participants with the admin token (kept in this tab only).
"use strict";
const $ = (id) => document.getElementById(id);
const SHOWN = ["participant", "platform_id", "condition", "phase", "started", "minutes", "training_s", "main_s",
  "dropout_stage", "end_reason", "quiz_attempts", "quiz_passed", "training_passed", "attention_ok",
  "manipulation_ok", "checks_passed", "reconnects", "paused_s", "latency_ms_median", "viewport"];
function esc(t) { return String(t ?? "").replace(/[&<>"]/g, (ch) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[ch]); }
function cell(v) { return v === null || v === undefined || v === "" ? '<td class="muted">-</td>' : `<td>${esc(v === true ? "yes" : v === false ? "no" : v)}</td>`; }

async function load() {
  const token = sessionStorage.getItem("xcook-admin");
  if (!token) return;
  const r = await fetch("/api/admin/participants", { headers: { Authorization: "Bearer " + token } });
  if (!r.ok) { $("error").textContent = r.status === 403 ? "That is not the admin token." : `Error ${r.status}`; return; }
  $("error").textContent = "";
  const d = await r.json();
  $("summary").textContent = `${d.participants.length} participants; ${d.open_games} games open, ${d.playing} playing now.`;
  const phases = [...new Set(Object.values(d.conditions).flatMap((t) => Object.keys(t)).filter((k) => k !== "all"))].sort();
  $("totals").innerHTML = `<tr><th>condition</th><th>all</th>${phases.map((p) => `<th>${esc(p)}</th>`).join("")}</tr>` +
    Object.entries(d.conditions).map(([c, t]) => `<tr><td>${esc(c)}</td>${cell(t.all)}${phases.map((p) => cell(t[p] || 0)).join("")}</tr>`).join("");
  $("people").innerHTML = `<tr>${SHOWN.map((k) => `<th>${esc(k.replace(/_/g, " "))}</th>`).join("")}</tr>` +
    d.participants.map((p) => `<tr class="${esc(p.phase)}">${SHOWN.map((k) => cell(p[k])).join("")}</tr>`).join("");
}
$("login").onsubmit = (e) => {
  e.preventDefault();
  sessionStorage.setItem("xcook-admin", $("token").value);
  load();
};
load();
setInterval(load, 10000);
