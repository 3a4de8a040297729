// Morvarid console page: plain JavaScript, no build step. Talks to the console process
// over one WebSocket (/ws); the console relays the boat's morvarid.shore/1 messages.
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const state = {
    page: null, you: false, holder: null, link: null, path: null, tel: null,
    trail: [], req: 0, picking: 0, alerts: {}, history: [],
    domUpdates: [],   // [telemetry seq, Date.now(), ms spent] of each DOM update (bench_console.py)
  };
  window.morvarid = state;

  // ------------------------------------------------------------------ map
  // canvas, not one SVG element per sounding: thousands of soundings and a long trail
  // stay cheap to redraw at 10 Hz
  const map = L.map("map", { zoomControl: true, attributionControl: true, maxZoom: 22, preferCanvas: true })
    .setView([0, 0], 2);
  state.map = map;
  L.control.scale({ metric: true, imperial: false, maxWidth: 160 }).addTo(map);
  const layers = {
    grid: L.layerGroup().addTo(map),
    area: L.layerGroup().addTo(map),
    path: L.layerGroup().addTo(map),
    preview: L.layerGroup().addTo(map),
    sonar: L.layerGroup().addTo(map),
    trail: L.layerGroup().addTo(map),
    boat: L.layerGroup().addTo(map),
    obstacles: L.layerGroup().addTo(map),
    picks: L.layerGroup().addTo(map),
  };
  state.layers = layers;
  const trailLine = L.polyline([], { color: "#0d47a1", weight: 2, opacity: 0.8 }).addTo(layers.trail);
  const boatIcon = L.divIcon({
    className: "boat-icon", iconSize: [28, 28], iconAnchor: [14, 14],
    html: '<svg width="28" height="28" viewBox="-14 -14 28 28"><g id="boat-rot">' +
      '<path d="M0,-12 L7,9 L0,5 L-7,9 Z" fill="#ff6f00" stroke="#000" stroke-width="1"/></g></svg>',
  });
  let boat = null;
  let basemap = null;
  let centred = false;

  function niceStep(span) {
    const steps = [1e-5, 2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 0.01, 0.02, 0.05,
      0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 30];
    for (const s of steps) if (span / s <= 8) return s;
    return 30;
  }
  function decimals(step) { return Math.max(0, Math.ceil(-Math.log10(step))); }
  function drawGrid() {
    layers.grid.clearLayers();
    const b = map.getBounds();
    const step = niceStep(Math.max(b.getNorth() - b.getSouth(), b.getEast() - b.getWest()));
    const nd = decimals(step);
    const style = { color: "#7890a8", weight: 1, opacity: 0.45, interactive: false };
    for (let lat = Math.ceil(b.getSouth() / step) * step; lat < b.getNorth(); lat += step) {
      L.polyline([[lat, b.getWest()], [lat, b.getEast()]], style).addTo(layers.grid);
      L.marker([lat, b.getWest()], { interactive: false, icon: L.divIcon({ className: "grid-label",
        html: lat.toFixed(nd) + "°", iconAnchor: [-2, 12] }) }).addTo(layers.grid);
    }
    for (let lon = Math.ceil(b.getWest() / step) * step; lon < b.getEast(); lon += step) {
      L.polyline([[b.getSouth(), lon], [b.getNorth(), lon]], style).addTo(layers.grid);
      L.marker([b.getSouth(), lon], { interactive: false, icon: L.divIcon({ className: "grid-label",
        html: lon.toFixed(nd) + "°", iconAnchor: [-2, 14] }) }).addTo(layers.grid);
    }
  }
  map.on("moveend zoomend", () => { if (map.hasLayer(layers.grid)) drawGrid(); });
  drawGrid();

  function bearing(a, b) {
    const r = Math.PI / 180, dl = (b[1] - a[1]) * r;
    const y = Math.sin(dl) * Math.cos(b[0] * r);
    const x = Math.cos(a[0] * r) * Math.sin(b[0] * r) - Math.sin(a[0] * r) * Math.cos(b[0] * r) * Math.cos(dl);
    return Math.atan2(y, x) / r;
  }
  function arrow(at, deg, color) {
    return L.marker(at, { interactive: false, icon: L.divIcon({ className: "", iconSize: [16, 16],
      iconAnchor: [8, 8], html: `<svg width="16" height="16" viewBox="-8 -8 16 16" style="transform:rotate(${deg}deg)">` +
        `<path d="M0,-7 L5,5 L0,2 L-5,5 Z" fill="${color}"/></svg>` }) });
  }
  function drawLines(group, path, opts) {
    group.clearLayers();
    if (!path) return [];
    if (path.points && path.points.length > 1 && opts.points)
      L.polyline(path.points, { color: "#546e7a", weight: 1, dashArray: "3 4" }).addTo(group);
    return (path.lines || []).map((ln) => {
      const pl = L.polyline([ln.start, ln.end], { color: opts.color, weight: 3, dashArray: opts.dash })
        .addTo(group);
      const mid = [(ln.start[0] + ln.end[0]) / 2, (ln.start[1] + ln.end[1]) / 2];
      arrow(mid, bearing(ln.start, ln.end), opts.color).addTo(group);
      return pl;
    });
  }
  let lineLayers = [];
  let highlighted = null;   // the line drawn as active: restyled only when it changes
  function drawPath() {
    lineLayers = drawLines(layers.path, state.path, { color: "#2e7d32", points: true });
    highlighted = null;
    highlightActive();
  }
  function highlightActive() {
    const k = state.tel && state.tel.line;
    if (k === highlighted) return;
    highlighted = k;
    lineLayers.forEach((pl, i) => pl.setStyle(i + 1 === k
      ? { color: "#d50000", weight: 5 } : { color: "#2e7d32", weight: 3 }));
  }
  function drawArea(corners) {
    layers.area.clearLayers();
    if (corners && corners.length === 4)
      L.polygon(corners, { color: "#6a1b9a", weight: 2, fillOpacity: 0.06 }).addTo(layers.area);
  }
  function depthColour(d) {
    const t = Math.max(0, Math.min(1, d / 20));   // 0 m red ... 20 m and deeper dark blue
    return `hsl(${Math.round(t * 230)}, 85%, ${Math.round(50 - 20 * t)}%)`;
  }
  let sonarN = 0;
  function addSounding(tel) {
    const d = tel.depth && tel.depth.center;
    if (d == null || tel.lat == null || (sonarN++ % 5) !== 0) return;
    L.circleMarker([tel.lat, tel.lon], { radius: 3, stroke: false, fillOpacity: 0.9,
      fillColor: depthColour(d) }).bindTooltip(`${d.toFixed(2)} m`).addTo(layers.sonar);
    const all = layers.sonar.getLayers();
    if (all.length > 4000) layers.sonar.removeLayer(all[0]);
  }
  let obstaclesShown = "[]";
  function drawObstacles(obs) {
    const key = JSON.stringify(obs || []);   // redrawn only when the boat's list changes
    if (key === obstaclesShown) return;
    obstaclesShown = key;
    layers.obstacles.clearLayers();
    for (const o of obs || []) {
      const p = Array.isArray(o) ? o : [o.lat, o.lon];
      if (p[0] == null) continue;
      const style = { color: "#b71c1c", weight: 2, fillOpacity: 0.3 };
      // a tracked obstacle (obstacle_node): its extent in metres, id, speed and age
      const shape = o.radius > 0 ? L.circle(p, { radius: o.radius, ...style })
        : L.circleMarker(p, { radius: 7, ...style });
      const speed = o.vx == null ? null : Math.hypot(o.vx, o.vy);
      const tip = o.id == null ? "obstacle" : `obstacle ${o.id}: r ${o.radius.toFixed(1)} m` +
        (speed == null ? "" : `, ${speed.toFixed(1)} m/s`) + (o.age == null ? "" : `, ${o.age.toFixed(0)} s`);
      shape.bindTooltip(tip).addTo(layers.obstacles);
    }
  }

  // ------------------------------------------------------------------ telemetry
  const fmt = (x, nd, unit) => (x == null ? "-" : x.toFixed(nd) + (unit || ""));
  function hms(s) {
    if (s == null) return "-";
    s = Math.round(s);
    const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), r = s % 60;
    return (h ? h + ":" + String(m).padStart(2, "0") : m) + ":" + String(r).padStart(2, "0");
  }
  // the telemetry fields: elements looked up once, text written only when it changes
  const cells = {};
  function show(id, text) {
    const c = cells[id] || (cells[id] = { el: $(id), text: null });
    if (c.text !== text) { c.el.textContent = text; c.text = text; }
  }
  let heading = null;
  function onTelemetry(t) {
    const t0 = performance.now();
    state.tel = t;
    show("t-lat", fmt(t.lat, 7, "°"));
    show("t-lon", fmt(t.lon, 7, "°"));
    show("t-heading", fmt(t.heading, 1, "°"));
    show("t-speed", fmt(t.speed, 2, " m/s"));
    const d = t.depth || {};
    show("t-depth-port", fmt(d.port, 2, " m"));
    show("t-depth-center", fmt(d.center, 2, " m"));
    show("t-depth-stbd", fmt(d.stbd, 2, " m"));
    show("t-water-temp", fmt(t.water_temp, 1, " °C"));
    show("t-battery", t.battery_voltage == null ? "-" :
      t.battery_voltage.toFixed(1) + " V" + (t.battery_fraction == null ? "" : ` (${Math.round(t.battery_fraction * 100)} %)`));
    show("t-mode", t.mode || "-");
    show("t-failsafes", (t.failsafes || []).join(", ") || "none");
    show("t-time", fmt(t.t, 1, " s"));
    show("t-line", t.lines ? `line ${t.line} of ${t.lines}` : "-");
    show("t-percent", t.fraction == null ? "-" : (t.fraction * 100).toFixed(1) + " %");
    show("t-time-left", hms(t.time_left));
    show("t-state", t.state || "-");
    // simulated data says so (the sim profile's shore link): a badge beside the title
    const sim = t.simulated === true;
    if (sim !== state.simulated) {
      state.simulated = sim;
      $("sim-badge").hidden = !sim;
      document.body.classList.toggle("simulated", sim);
    }
    show("t-source", t.source || "-");
    const cte = t.cte;   // + to port (left) of the path direction
    show("t-cte", cte == null ? "cross-track -" :
      `cross-track ${Math.abs(cte).toFixed(2)} m ${cte > 0 ? "left" : cte < 0 ? "right" : ""}`);
    const left = cte == null ? "50%" : (50 - Math.max(-1, Math.min(1, cte / 10)) * 50).toFixed(1) + "%";
    if (cells.xte !== left) { $("xte-mark").style.left = left; cells.xte = left; }
    if (t.lat != null && t.lon != null) {
      const p = [t.lat, t.lon];
      if (!boat) boat = L.marker(p, { icon: boatIcon, interactive: false }).addTo(layers.boat);
      else boat.setLatLng(p);
      const g = boat.getElement() && boat.getElement().querySelector("#boat-rot");
      if (g && t.heading != null && t.heading !== heading) {
        g.setAttribute("transform", `rotate(${t.heading})`);
        heading = t.heading;
      }
      const last = state.trail[state.trail.length - 1];
      if (!last || map.distance(last, p) > 0.3) {   // a point per 0.3 m moved, 3000 at most
        state.trail.push(p);
        if (state.trail.length > 3000) { state.trail.splice(0, 500); trailLine.setLatLngs(state.trail); }
        else trailLine.addLatLng(p);
      }
      if (!centred) { map.setView(p, 18); centred = true; }
      addSounding(t);
    }
    drawObstacles(t.obstacles);
    highlightActive();
    checkAlerts();
    state.domUpdates.push([t.seq, Date.now(), performance.now() - t0]);
    if (state.domUpdates.length > 5000) state.domUpdates.splice(0, 1000);
  }

  // ------------------------------------------------------------------ alerts
  function alert(key, on, text) {
    const was = !!state.alerts[key];
    if (!!on === was && (!on || state.alerts[key] === text)) return;   // unchanged: no DOM work
    if (on && was) {
      state.alerts[key] = text;   // the same alert, a new text (the link's age)
    } else if (on && !was) {
      state.alerts[key] = text;
      const li = document.createElement("li");
      li.textContent = `${new Date().toLocaleTimeString()} ${text}`;
      $("alert-history").prepend(li);
      state.history.push(text);
    } else if (!on && was) {
      delete state.alerts[key];
      const li = document.createElement("li");
      li.textContent = `${new Date().toLocaleTimeString()} cleared: ${was ? key : ""}`;
      $("alert-history").prepend(li);
    }
    const active = Object.values(state.alerts);
    $("alert-bar").classList.toggle("active", active.length > 0);
    $("alerts-active").textContent = active.length ? active.join(" | ") : "no alerts";
    $("alert-count").textContent = String(state.history.length);
  }
  function checkAlerts() {
    const t = state.tel, l = state.link;
    const stale = !l || l.stale;
    alert("link", stale, "LINK LOST: " + (l ? (l.connected ? `no telemetry for ${fmt(l.age, 1, " s")}` : l.reason) : "no link"));
    if (!t) return;
    const fs = t.failsafes || [];
    for (const k of Object.keys(state.alerts)) if (k.startsWith("fs:") && !fs.includes(k.slice(3))) alert(k, false);
    for (const f of fs) alert("fs:" + f, true, "FAILSAFE " + f);
    const d = t.depth || {}, depths = [d.port, d.center, d.stbd].filter((x) => x != null);
    const shallow = parseFloat($("shallow").value);
    const minD = depths.length ? Math.min(...depths) : null;
    alert("shallow", !stale && minD != null && minD < shallow, `SHALLOW WATER ${fmt(minD, 2, " m")}`);
    alert("gnss", !stale && (t.lat == null || (t.fix != null && t.fix < 0)), "GNSS LOST");
  }

  // ------------------------------------------------------------------ link and control
  function onLink(l) {
    state.link = l;
    const el = $("link-state");
    el.textContent = l.stale
      ? (l.connected ? `boat ${l.boat}: STALE (${fmt(l.age, 1, " s")})` : `boat ${l.boat}: LINK DOWN`)
      : `boat ${l.boat}: connected`;
    el.className = l.stale ? "bad" : "ok";
    $("t-link-age").textContent = l.age == null ? "-" : l.age.toFixed(1) + " s" + (l.stale ? " STALE" : "");
    checkAlerts();
  }
  function onControl(c) {
    state.page = c.page; state.you = c.you; state.holder = c.holder;
    const el = $("control-state");
    el.textContent = c.you ? `page ${c.page}: you hold control`
      : `page ${c.page}: read-only (${c.holder == null ? "nobody holds control" : "page " + c.holder + " holds control"})`;
    el.className = c.you ? "rw" : "ro";
    $("take-control").hidden = c.you;
    $("release-control").hidden = !c.you;
    for (const b of document.querySelectorAll("button.cmd, #pick-corners")) b.disabled = !c.you;
  }
  function log(text) {
    const li = document.createElement("li");
    li.textContent = `${new Date().toLocaleTimeString()} ${text}`;
    $("log").prepend(li);
    while ($("log").children.length > 50) $("log").lastChild.remove();
  }

  // ------------------------------------------------------------------ commands
  const pending = {};
  function send(obj) { if (ws && ws.readyState === 1) ws.send(JSON.stringify(obj)); }
  function command(cmd, args) {
    const req = ++state.req;
    pending[req] = cmd;
    $("answer").textContent = `${cmd}: sent, waiting for the boat…`;
    $("answer").className = "";
    send({ type: "cmd", req, cmd, args: args || {} });
  }
  function missionArgs() {
    const corners = [];
    for (let i = 1; i <= 4; i++) {
      const lat = parseFloat($(`c${i}-lat`).value), lon = parseFloat($(`c${i}-lon`).value);
      if (!isFinite(lat) || !isFinite(lon)) throw new Error(`corner ${i}: latitude and longitude needed`);
      corners.push([lat, lon]);
    }
    const num = (id) => {
      const v = parseFloat($(id).value);
      if (!isFinite(v)) throw new Error(`${id.replace("-", " ")}: a number is needed`);
      return v;
    };
    return { corners, line_spacing: num("line-spacing"), point_spacing: num("point-spacing"), speed: num("speed") };
  }
  function withMission(cmd) {
    try { command(cmd, missionArgs()); } catch (e) {
      $("answer").textContent = `${cmd}: not sent: ${e.message}`; $("answer").className = "refused";
    }
  }
  function onReply(r) {
    delete pending[r.req];
    const extra = r.lines != null ? ` (${r.lines} lines)` : "";
    $("answer").textContent = `${r.cmd}: ${r.ok ? "ok" : "REFUSED"}: ${r.reason}${extra}`;
    $("answer").className = r.ok ? "" : "refused";
    if (r.cmd === "preview") drawLines(layers.preview, r.ok ? r.path : null, { color: "#ef6c00", dash: "8 6" });
    if (r.cmd === "mission" && r.ok) layers.preview.clearLayers();
  }
  function updatePicks() {
    layers.picks.clearLayers();
    const pts = [];
    for (let i = 1; i <= 4; i++) {
      const lat = parseFloat($(`c${i}-lat`).value), lon = parseFloat($(`c${i}-lon`).value);
      if (isFinite(lat) && isFinite(lon)) {
        pts.push([lat, lon]);
        L.circleMarker([lat, lon], { radius: 5, color: "#6a1b9a" }).bindTooltip(String(i), { permanent: true })
          .addTo(layers.picks);
      }
    }
    if (pts.length > 1) L.polyline(pts.length === 4 ? [...pts, pts[0]] : pts, { color: "#6a1b9a", dashArray: "4 4" })
      .addTo(layers.picks);
  }
  map.on("click", (e) => {
    if (!state.picking) return;
    const i = state.picking;
    $(`c${i}-lat`).value = e.latlng.lat.toFixed(7);
    $(`c${i}-lon`).value = e.latlng.lng.toFixed(7);
    updatePicks();
    state.picking = i < 4 ? i + 1 : 0;
    document.body.classList.toggle("picking", state.picking > 0);
    $("pick-corners").textContent = state.picking ? `click corner ${state.picking} of 4…` : "Pick 4 corners on the map";
  });
  $("pick-corners").onclick = () => {
    for (let i = 1; i <= 4; i++) { $(`c${i}-lat`).value = ""; $(`c${i}-lon`).value = ""; }
    updatePicks();
    state.picking = 1;
    document.body.classList.add("picking");
    $("pick-corners").textContent = "click corner 1 of 4…";
  };
  for (let i = 1; i <= 4; i++) for (const k of ["lat", "lon"]) $(`c${i}-${k}`).onchange = updatePicks;
  $("btn-preview").onclick = () => withMission("preview");
  $("btn-mission").onclick = () => withMission("mission");
  $("btn-start").onclick = () => command("start");
  $("btn-pause").onclick = () => command("pause");
  $("btn-resume").onclick = () => command("resume");
  $("btn-abort").onclick = () => command("abort");
  $("btn-hold").onclick = () => command("set_mode", { mode: "hold" });
  $("btn-return").onclick = () => command("set_mode", { mode: "return" });
  $("btn-stop").onclick = () => command("set_mode", { mode: "stop" });
  $("take-control").onclick = () => send({ type: "take_control" });
  $("release-control").onclick = () => send({ type: "release_control" });
  for (const name of ["path", "sonar", "trail", "preview", "grid"]) {
    $(`layer-${name}`).onchange = (e) => {
      const on = e.target.checked;
      if (on) { map.addLayer(layers[name]); if (name === "grid") drawGrid(); } else map.removeLayer(layers[name]);
    };
  }
  $("layer-basemap").onchange = (e) => { if (basemap) (e.target.checked ? map.addLayer(basemap) : map.removeLayer(basemap)); };

  // ------------------------------------------------------------------ WebSocket
  let ws = null;
  function connect() {
    ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
    ws.onmessage = (ev) => {
      const m = JSON.parse(ev.data);
      switch (m.type) {
        case "telemetry": onTelemetry(m); break;
        case "path": state.path = m; drawPath(); break;
        case "link": onLink(m); break;
        case "control": onControl(m); break;
        case "reply": onReply(m); log(`${m.cmd}: ${m.ok ? "ok" : "REFUSED"}: ${m.reason}`); break;
        case "note": log(m.text); break;
        case "area": drawArea(m.corners); break;
        case "event": log(`boat: ${m.event} ${m.accepted === false ? "REFUSED" : ""} ${m.reason || ""}`); break;
        case "welcome":
          onLink(m.link);
          if (m.basemap && !basemap) {
            basemap = L.tileLayer("/tiles/{z}/{x}/{y}", { minZoom: m.basemap.minzoom, maxNativeZoom: m.basemap.maxzoom,
              maxZoom: 22, attribution: m.basemap.attribution }).addTo(map);
            basemap.bringToBack();
            $("basemap-toggle").hidden = false;
          }
          break;
      }
    };
    ws.onclose = () => {   // the console went away or dropped us: try again every 2 s
      $("link-state").textContent = "console connection closed: reconnecting…";
      $("link-state").className = "bad";
      for (const b of document.querySelectorAll("button.cmd, #pick-corners")) b.disabled = true;
      state.reconnects = (state.reconnects || 0) + 1;
      setTimeout(connect, 2000);
    };
  }
  onControl({ page: "?", you: false, holder: null });
  connect();
})();
