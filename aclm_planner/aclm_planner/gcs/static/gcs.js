// ACLM ground-station page: draws the events of gcs_web_node's WebSocket on a Leaflet map and
// sends the pilot's choices back. No network beyond the node itself (a base map only if the
// node's tile_url parameter names one). window.gcs exposes the page's state for tests.
// The node answers only its own page: the token it made at start comes with the page's URL
// (?token=...) and goes with every request (the WebSocket's query, the API's X-ACLM-Token header).
"use strict";

const TOKEN = new URLSearchParams(location.search).get("token") || "";

const FT_PER_M = 3.28084;
const S = {
  config: {}, plans: {}, finalId: null, emergencyId: "", sites: null, aircraft: null, track: [],
  activePlanId: null, handoff: null, handoffs: {}, errors: [], traffic: null,
  emergency: null, emergencyRequests: [], armed: null,
  stats: {aircraftUpdates: 0, planUpdates: 0, trafficUpdates: 0, events: 0},
};
window.gcs = S;

const map = L.map("map", {preferCanvas: false, zoomControl: true}).setView([38.85, -77.04], 9);
const layers = {
  traffic: L.layerGroup().addTo(map), corridors: L.layerGroup().addTo(map), nofly: L.layerGroup().addTo(map),
  sites: L.layerGroup().addTo(map), plans: L.layerGroup().addTo(map), live: L.layerGroup().addTo(map),
  aircraft: L.layerGroup().addTo(map),
};
L.control.layers(null, {
  "Traffic density (kappa)": layers.traffic, "Helicopter corridors": layers.corridors,
  "Prohibited areas": layers.nofly, "Runways and ranked sites": layers.sites, "Plans": layers.plans,
  "Live traffic (ADS-B)": layers.live, "Aircraft": layers.aircraft,
}, {collapsed: false}).addTo(map);
L.control.scale({imperial: true}).addTo(map);
const legend = L.control({position: "bottomright"});
legend.onAdd = () => {
  const div = L.DomUtil.create("div", "legend");
  div.innerHTML = [["#3af", "solid", "final plan"], ["#aaa", "dashed", "provisional plan"],
    ["#c6f", "dashed", "alternative"], ["#4e4", "solid", "plan to a chosen site"], ["#fd4", "solid", "aircraft track"],
    ["#f33", "solid", "prohibited area"], ["#f90", "solid", "helicopter corridor"],
    ["#2ee", "solid", "live traffic: 60 s velocity vector"], ["#2ee", "dotted", "live traffic: predicted band (2 min)"],
    ["#f44", "solid", "track closest to the final plan, minima lost"]]
    .map(([c, st, t]) => `<div><span style="border-top:3px ${st} ${c}"></span>${t}</div>`).join("")
    + '<div><span class="heat"></span>traffic density kappa (column max)</div>'
    + '<div><span class="dot"></span>ranked site (size = rank)</div>';
  return div;
};
legend.addTo(map);

const planLines = {};  // role -> L.Polyline (provisional, final, alternative, site)
const track = L.polyline([], {className: "aircraft-track", weight: 2}).addTo(layers.aircraft);
const aircraft = L.circleMarker([0, 0], {radius: 7, className: "aircraft-marker", color: "#fd4", fillOpacity: 1});
const heading = L.polyline([], {className: "aircraft-heading", color: "#fd4", weight: 2});
let fitted = false;

const $ = (id) => document.getElementById(id);
const esc = (t) => String(t).replace(/[&<>"']/g, (c) => ({"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;",
  "'": "&#39;"}[c]));
const fmt = (v, d = 2) => (typeof v === "number" && isFinite(v) ? v.toFixed(d) : "–");
const siteLabel = (s) => `${s.airport_ident} ${s.runway}`;

// ------------------------------------------------------------------ WebSocket
let ws = null;
function connect() {
  ws = new WebSocket(`ws://${location.host}/ws?token=${encodeURIComponent(TOKEN)}`);
  ws.onopen = () => { $("conn").textContent = "live"; $("conn").className = "badge on"; };
  ws.onclose = () => {
    $("conn").textContent = "disconnected"; $("conn").className = "badge off";
    whyRefused();
    setTimeout(connect, 1000);
  };
  ws.onmessage = (ev) => {
    let e;
    try { e = JSON.parse(ev.data); } catch (err) { return showError("page", `unreadable event: ${err}`); }
    S.stats.events += 1;
    const handler = HANDLERS[e.type];
    if (handler) handler(e.data);
  };
}
S.send = (text) => ws.send(text);  // raw request (tests send malformed ones)

// a browser hides why a WebSocket handshake failed: ask the API, whose refusal says it in one line
function whyRefused() {
  fetch("/api/snapshot", {headers: {"X-ACLM-Token": TOKEN}, cache: "no-store"}).then((r) => {
    if (r.status === 401 || r.status === 403 || r.status === 421) {
      r.text().then((t) => { $("conn").textContent = `refused (${r.status}): ${t.trim()}`; });
    }
  }).catch(() => {});
}
function choose(option, extra = {}) {
  S.send(JSON.stringify({type: "choice", option, plan_id: S.finalId || "", ...extra}));
}
$("btn-accept").onclick = () => choose("final");
$("btn-alternative").onclick = () => choose("alternative");

// ------------------------------------------------------------------ handlers
const HANDLERS = {
  config(c) {
    S.config = c;
    if (c.tile_url) L.tileLayer(c.tile_url, {attribution: c.tile_attribution || "", maxZoom: 18}).addTo(map);
  },
  summary(s) {
    const r = s.region;
    if (!fitted) { map.fitBounds([[r.lat_min_deg, r.lon_min_deg], [r.lat_max_deg, r.lon_max_deg]]); fitted = true; }
  },
  layers(l) {
    layers.traffic.clearLayers(); layers.corridors.clearLayers(); layers.nofly.clearLayers();
    const t = l.traffic;
    for (const [lat, lon, k] of t.cells) {
      L.rectangle([[lat - t.dlat_deg / 2, lon - t.dlon_deg / 2], [lat + t.dlat_deg / 2, lon + t.dlon_deg / 2]], {
        stroke: false, fillColor: heat(k), fillOpacity: 0.2 + 0.6 * k, interactive: false, className: "traffic-cell",
      }).addTo(layers.traffic);
    }
    const prism = (p, group, color, cls) => L.polygon(p.ring, {color, weight: 2, fillOpacity: 0.12, className: cls})
      .bindTooltip(`${esc(p.name)}: ${(p.floor_msl_m * FT_PER_M).toFixed(0)}–${(p.ceiling_msl_m * FT_PER_M).toFixed(0)}`
        + " ft MSL").addTo(group);
    l.corridors.forEach((p) => prism(p, layers.corridors, "#f90", "corridor"));
    l.nofly.forEach((p) => prism(p, layers.nofly, "#f33", "nofly"));
  },
  emergency(e) {
    const isNew = e.emergency_id !== S.emergencyId;
    if (isNew) newEmergency(e.emergency_id);
    S.emergency = e;
    const s = e.state;
    $("emergency").textContent = `${e.kind} ${e.emergency_id} at ${(s.alt_msl_m * FT_PER_M).toFixed(0)} ft`;
    if (isNew) log("emergency-log", `emergency ${e.emergency_id}: ${e.kind} at ${(s.alt_msl_m * FT_PER_M).toFixed(0)} ft`);
  },
  sites(r) { S.sites = r; drawSites(); },
  state(p) { onAircraft(p); },
  track(points) { S.track = points.map((p) => [p.lat_deg, p.lon_deg]); track.setLatLngs(S.track);
    if (points.length) onAircraft(points[points.length - 1], false); },
  plan(p) { onPlan(p); },
  plan_status(p) {
    log("plan-log", `${p.phase}${p.plan_id ? " " + p.plan_id : ""}: ${p.error_name} ${p.error_msg}`, p.phase === "failed");
    if (p.phase === "failed" && p.plan_id && p.plan_id.includes(".site.")) {
      showError(p.error_name, p.error_msg);
    }
  },
  handoff_status(h) { onHandoff(h); },
  traffic(t) { S.traffic = t; S.stats.trafficUpdates += 1; drawTraffic(); },
  handoff_state(st) {
    if (!S.handoff) $("handoff").textContent = `bridge: ${st.detail}`;
  },
  choice_error(e) { showError(e.error_name, e.error_msg); },
  emergency_confirm(c) { armConfirm(c); },
  emergency_request_sent(r) {
    S.emergencyRequests.push(r);
    log("emergency-log", `request sent: ${r.kind} (${r.reason || ""}); waiting for the emergency`);
  },
  emergency_request_error(e) {
    log("emergency-log", `request refused: ${e.error_name}: ${e.error_msg}`, true);
    showError(e.error_name, e.error_msg);
  },
  choice_sent(c) {
    log("choice-log", `sent: ${c.option}${c.site ? " " + siteLabel(c.site) : ""} (${c.choice_id}, by ${c.chooser})`);
  },
};

// ------------------------------------------------------------------ engine-failure trigger
// Two steps, both checked by the node: the first click arms (the node answers a single-use
// confirm_id), the confirm button sends it back within the node's window; else nothing is sent.
let armTimer = null;
$("btn-engine-failure").onclick = () => {
  S.send(JSON.stringify({type: "emergency_request", step: "arm", kind: "engine_out"}));
};
function armConfirm(c) {
  S.armed = {confirmId: c.confirm_id, kind: c.kind, until: Date.now() + c.window_s * 1000};
  $("engine-confirm").hidden = false;
  clearInterval(armTimer);
  const tick = () => {
    const left = (S.armed.until - Date.now()) / 1000;
    if (left <= 0) { disarm("not confirmed in time: nothing sent"); return; }
    $("engine-confirm-left").textContent = `${left.toFixed(0)} s`;
  };
  tick();
  armTimer = setInterval(tick, 250);
}
function disarm(why) {
  clearInterval(armTimer);
  S.armed = null;
  $("engine-confirm").hidden = true;
  if (why) log("emergency-log", why);
}
$("btn-engine-confirm").onclick = () => {
  if (!S.armed) return;
  const req = {type: "emergency_request", step: "confirm", kind: S.armed.kind, confirm_id: S.armed.confirmId,
    reason: "engine failure declared by the operator on the ground-station page"};
  disarm("");
  S.send(JSON.stringify(req));
};
$("btn-engine-cancel").onclick = () => disarm("cancelled: nothing sent");

function newEmergency(eid) {
  S.emergencyId = eid; S.plans = {}; S.finalId = null; S.activePlanId = null; S.chosen = null; S.zoomedTo = null;
  for (const role of Object.keys(planLines)) { layers.plans.removeLayer(planLines[role]); delete planLines[role]; }
  $("plans").tBodies[0].innerHTML = "";
}

// ------------------------------------------------------------------ aircraft
function onAircraft(p, live = true) {
  S.aircraft = p;
  const ll = [p.lat_deg, p.lon_deg];
  if (!layers.aircraft.hasLayer(aircraft)) { aircraft.addTo(layers.aircraft); heading.addTo(layers.aircraft); }
  aircraft.setLatLng(ll);
  const tip = `${(p.alt_msl_m * FT_PER_M).toFixed(0)} ft, ${(p.airspeed_mps * 1.94384).toFixed(0)} kt, `
    + `course ${p.course_deg.toFixed(0)}°`;
  if (aircraft.getTooltip()) aircraft.setTooltipContent(tip); else aircraft.bindTooltip(tip);
  const d = 0.02, c = p.course_deg * Math.PI / 180;
  heading.setLatLngs([ll, [p.lat_deg + d * Math.cos(c), p.lon_deg + d * Math.sin(c) / Math.cos(p.lat_deg * Math.PI / 180)]]);
  if (live) {
    S.stats.aircraftUpdates += 1;
    S.track.push(ll);
    if (S.track.length > 5000) S.track.shift();
    track.setLatLngs(S.track);
  }
  scheduleProfile();
}

// ------------------------------------------------------------------ plans
function roleOf(p) {
  if (p.provisional) return "provisional";
  if (p.plan_id.includes(".site.")) return "site";
  return "final";
}

function onPlan(p) {
  if (p.emergency_id && p.emergency_id !== S.emergencyId) newEmergency(p.emergency_id);
  S.plans[p.plan_id] = p;
  S.stats.planUpdates += 1;
  const role = roleOf(p);
  if (role === "final") S.finalId = p.plan_id;
  drawPlan(role, p.waypoints, p);
  if (!S.zoomedTo) {  // the first plan of an emergency: show it and the sites around it
    S.zoomedTo = p.plan_id;
    map.fitBounds(planLines[role].getBounds().pad(0.6));
  }
  if (role === "final" || role === "site") {
    if (p.alternative) {
      drawPlan("alternative", p.alternative.waypoints, p);
      S.plans[`${p.plan_id.slice(0, 60)}.alt`] = {...p, ...p.alternative, plan_id: `${p.plan_id.slice(0, 60)}.alt`,
        provisional: false, alternativeOf: p.plan_id};
    }
  }
  // the profile follows the plan chosen for the hand-off, else the final plan, else the newest provisional
  S.activePlanId = (S.chosen && S.plans[S.chosen]) ? S.chosen : (S.finalId || p.plan_id);
  drawPlanTable();
  drawTraffic();
  scheduleProfile();
}

function drawPlan(role, waypoints, p) {
  const ll = waypoints.map((w) => [w.lat_deg, w.lon_deg]);
  const dash = {provisional: "6 6", alternative: "8 5", final: null, site: null}[role];
  if (!planLines[role]) {
    planLines[role] = L.polyline(ll, {className: `plan-${role}`, weight: role === "final" ? 4 : 3, dashArray: dash})
      .addTo(layers.plans);
  } else {
    planLines[role].setLatLngs(ll);
  }
  planLines[role].bindTooltip(`${role} ${esc(p.plan_id)}: ${p.method} to ${esc(siteLabel(p.site))}`);
}

function drawPlanTable() {
  const rows = [];
  for (const p of Object.values(S.plans)) {
    const v = p.validity.valid;
    rows.push(`<tr data-plan="${esc(p.plan_id)}"${p.plan_id === S.activePlanId ? ' class="active"' : ""}>`
      + `<td>${esc(p.plan_id.replace(S.emergencyId + ".", ""))}</td><td>${p.method}</td>`
      + `<td>${esc(siteLabel(p.site))}</td><td>${fmt(p.risk.sigma_a_s)}</td><td>${fmt(p.risk.sigma_g_s)}</td>`
      + `<td class="${v ? "ok" : "bad"}">${v ? "valid" : "INVALID"}</td>${trafficCell(p.traffic)}`
      + `<td>${p.planning_time_s !== undefined ? fmt(p.planning_time_s * 1000, 0) : ""}</td></tr>`);
  }
  $("plans").tBodies[0].innerHTML = rows.join("");
  const f = S.plans[S.finalId];
  if (f) {
    const failed = f.validity.checks.filter((c) => !c.passed);
    $("checks").innerHTML = `<div>final: ${esc(f.outcome)}, ${esc(f.method_reason || "")}</div>`
      + `<div>validator: <span class="${f.validity.valid ? "ok" : "bad"}">${f.validity.valid ? "valid" : "INVALID"}`
      + `</span> (${f.validity.checks.length} checks${failed.length ? ", failed: "
        + failed.map((c) => esc(c.name)).join(", ") : ""})</div>`
      + (f.traffic ? `<div id="traffic-verdict">traffic separation: ${trafficCell(f.traffic, "span")} `
        + `${esc(f.traffic.reason)}</div>` : '<div id="traffic-verdict">traffic separation: planned without '
        + "a traffic picture</div>");
  }
}

// the plan's separation from live traffic: minima kept, lost (hard minimum kept) or hard minimum violated
function trafficCell(t, tag = "td") {
  if (!t) return `<${tag}>–</${tag}>`;
  const [cls, text] = t.minima_kept ? ["ok", "kept"] : t.hard_minimum_kept ? ["warn", "minima lost"]
    : ["bad", "HARD MIN"];
  return `<${tag} class="${cls} traffic-cell">${text}</${tag}>`;
}

// ------------------------------------------------------------------ live traffic
function drawTraffic() {
  layers.live.clearLayers();
  const t = S.traffic;
  if (!t) return;
  const f = S.plans[S.finalId];
  const conflict = f && f.traffic && !f.traffic.minima_kept ? f.traffic.icao24 : null;
  const rows = [];
  for (const tr of t.tracks) {
    const bad = tr.icao24 === conflict;
    const color = bad ? "#f44" : "#2ee";
    L.polygon(tr.band, {color, weight: 1, dashArray: "2 4", fillOpacity: 0.07, interactive: false,
      className: "traffic-band"}).addTo(layers.live);
    if (tr.vector) L.polyline(tr.vector, {color, weight: 2, interactive: false, className: "traffic-vector"})
      .addTo(layers.live);
    const text = `${esc(tr.callsign || "")} ${tr.icao24}: ${fmt(tr.alt_ft, 0)} ft, `
      + (tr.ground_speed_kt === null ? "no velocity" : `${fmt(tr.ground_speed_kt, 0)} kt, course `
        + `${fmt(tr.course_deg, 0)}°, ${fmt(tr.vertical_rate_fpm, 0)} ft/min`)
      + `, age ${fmt(tr.age_s, 1)} s, ${tr.source}; band ±${fmt(tr.band_half_height_ft, 0)} ft at `
      + `${fmt(t.horizon_s, 0)} s`;
    L.circleMarker([tr.lat_deg, tr.lon_deg], {radius: 5, color, fillOpacity: 0.9,
      className: `traffic-track${bad ? " traffic-conflict" : ""}`})
      .bindTooltip(esc(tr.label), {permanent: true, direction: "right", offset: [6, 0], className: "traffic-label"})
      .bindPopup(text).addTo(layers.live);
    rows.push(`<li class="${bad ? "bad" : ""}">${text}</li>`);
  }
  const dropped = Object.entries(t.dropped).map(([k, v]) => `${k} ${v}`).join(", ");
  $("traffic-summary").textContent = `${t.tracks.length} tracks at ${new Date(t.stamp_s * 1000).toISOString()
    .slice(11, 19)} UTC` + (dropped ? `; dropped: ${dropped}` : "");
  $("traffic-list").innerHTML = rows.slice(0, 50).join("");
}

// ------------------------------------------------------------------ sites
function drawSites() {
  layers.sites.clearLayers();
  const html = [];
  for (const s of S.sites.sites) {
    const e = s.runway_end, label = siteLabel(e);
    const terms = Object.entries(s.terms || {}).map(([k, v]) => `${k} ${fmt(v, 3)}`).join(", ");
    const text = s.reachable ? `#${s.rank} ${label}: U = ${fmt(s.utility, 3)} (${terms})`
      : `${label}: not reachable: ${s.reason}`;
    L.circleMarker([e.threshold.lat_deg, e.threshold.lon_deg], {
      radius: s.reachable ? Math.max(4, 10 - s.rank) : 3, color: s.reachable ? "#4e4" : "#777",
      fillOpacity: 0.8, className: s.reachable ? "site-reachable" : "site-unreachable",
    }).bindTooltip(esc(text)).addTo(layers.sites);
    const btn = s.reachable ? ` <button class="btn-site" type="button" data-airport="${esc(e.airport_ident)}" `
      + `data-runway="${esc(e.runway)}">fly to ${esc(label)}</button>` : "";
    html.push(`<div class="site${s.reachable ? "" : " unreachable"}">${esc(text)}${btn}</div>`);
  }
  $("sites").innerHTML = html.join("");
  for (const b of document.querySelectorAll(".btn-site")) {
    b.onclick = () => choose("site", {site: {airport_ident: b.dataset.airport, runway: b.dataset.runway}});
  }
}

// ------------------------------------------------------------------ hand-off
function onHandoff(h) {
  S.handoff = h;
  if (h.plan_id) S.handoffs[h.plan_id] = h;  // the newest step of each plan's hand-off
  const who = h.chosen_by ? `, chosen by ${h.chosen_by}` : "";
  $("handoff").innerHTML = `<b>${esc(h.plan_id || "")}</b>: ${esc(h.step)} ${esc(h.result)}`
    + ` <span class="${h.ok ? "ok" : "bad"}">${h.ok ? "ok" : "failed"}</span>${esc(who)}`
    + (h.items_total ? ` (${h.items_sent}/${h.items_total} items)` : "");
  log("handoff-log", `${h.plan_id || ""} ${h.step} ${h.result}${who}: ${h.detail}`, !h.ok);
  const aw = $("awaiting");
  if (h.step === "awaiting_choice") {
    aw.hidden = false; aw.textContent = `awaiting your choice: ${h.detail}`;
  } else if (h.step === "choice" && h.ok && h.result !== "NOTED") {
    aw.hidden = true;
    S.chosen = h.plan_id;
    if (S.plans[h.plan_id]) { S.activePlanId = h.plan_id; drawPlanTable(); scheduleProfile(); }
  }
  if (h.step === "choice" && !h.ok) showError(h.result, h.detail);
}

function showError(name, message) {
  S.errors.push({name, message});
  log("errors", `${name}: ${message}`, true);
}

function log(id, text, bad = false) {
  const li = document.createElement("li");
  li.textContent = `${new Date().toISOString().slice(11, 19)} ${text}`;
  if (bad) li.className = "bad";
  const ol = $(id);
  ol.appendChild(li);
  while (ol.children.length > 100) ol.removeChild(ol.firstChild);
  ol.scrollTop = ol.scrollHeight;
}

// ------------------------------------------------------------------ altitude profile
let profileQueued = false;
function scheduleProfile() {
  if (!profileQueued) { profileQueued = true; setTimeout(() => { profileQueued = false; drawProfile(); }, 250); }
}

function drawProfile() {
  const cv = $("profile"), ctx = cv.getContext("2d");
  cv.width = cv.clientWidth || 900;
  const W = cv.width, H = cv.height, pad = 36;
  ctx.fillStyle = "#181818"; ctx.fillRect(0, 0, W, H);
  const p = S.plans[S.activePlanId];
  ctx.fillStyle = "#ccc"; ctx.font = "12px sans-serif";
  if (!p) { ctx.fillText("altitude profile: no plan yet", pad, 20); return; }
  const wps = p.waypoints, dist = [0];
  for (let i = 1; i < wps.length; i++) dist.push(dist[i - 1] + metres(wps[i - 1], wps[i]));
  const dMax = Math.max(dist[dist.length - 1], 1);
  const alts = wps.map((w) => w.alt_msl_m * FT_PER_M);
  const aMax = Math.max(...alts, S.aircraft ? S.aircraft.alt_msl_m * FT_PER_M : 0) * 1.05 + 1;
  const x = (d) => pad + (W - 2 * pad) * d / dMax, y = (a) => H - 20 - (H - 40) * a / aMax;
  ctx.strokeStyle = "#444"; ctx.beginPath(); ctx.moveTo(pad, y(0)); ctx.lineTo(W - pad, y(0)); ctx.stroke();
  ctx.strokeStyle = "#3af"; ctx.lineWidth = 2; ctx.beginPath();
  wps.forEach((w, i) => (i ? ctx.lineTo(x(dist[i]), y(alts[i])) : ctx.moveTo(x(0), y(alts[0]))));
  ctx.stroke(); ctx.lineWidth = 1;
  ctx.fillText(`altitude profile of ${p.plan_id} (${p.method} to ${siteLabel(p.site)}): `
    + `${alts[0].toFixed(0)} ft → ${alts[alts.length - 1].toFixed(0)} ft over ${(dMax / 1852).toFixed(1)} NM`, pad, 14);
  ctx.fillText(`${aMax.toFixed(0)} ft`, 2, y(aMax) + 10); ctx.fillText("0", 2, y(0));
  if (S.aircraft) {  // the aircraft at the plan point nearest to it, at its own altitude
    let best = 0, bestD = Infinity;
    wps.forEach((w, i) => { const d = metres(w, S.aircraft); if (d < bestD) { bestD = d; best = i; } });
    const ax = x(dist[best]), ay = y(S.aircraft.alt_msl_m * FT_PER_M);
    ctx.fillStyle = "#fd4"; ctx.beginPath(); ctx.arc(ax, ay, 5, 0, 2 * Math.PI); ctx.fill();
    ctx.fillText(`aircraft ${(S.aircraft.alt_msl_m * FT_PER_M).toFixed(0)} ft, ${(bestD / 1852).toFixed(2)} NM `
      + "from the plan", Math.min(ax + 8, W - 260), Math.max(ay - 6, 28));
  }
}

function metres(a, b) {  // equirectangular: enough for a profile's abscissa
  const k = Math.PI / 180, lat = (a.lat_deg + b.lat_deg) / 2 * k;
  const dx = (b.lon_deg - a.lon_deg) * k * Math.cos(lat), dy = (b.lat_deg - a.lat_deg) * k;
  return 6371000 * Math.hypot(dx, dy);
}

function heat(k) {  // kappa 0..1 -> yellow .. red
  const g = Math.round(220 * (1 - k));
  return `rgb(255,${g},40)`;
}

drawProfile();
connect();
