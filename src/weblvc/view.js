// aerofed live view: a WebLVC client in plain browser JavaScript (no build step, no
// library, nothing loaded from anywhere but the gateway that served the page).
//
// - WebLVC over ws://<this host>/weblvc: Connect (with Configure TimestampFormat 2 and
//   CRS EPSG:4326, SubscribeObject WebLVC:PhysicalEntity, SubscribeInteraction
//   aerofed:Acknowledge and aerofed:AutopilotCommand), reconnects by itself.
// - Map: a local equirectangular projection about the view's centre, so north and east
//   have the same scale there (x = dlon * cos(lat0) * R); a lat/lon graticule, a scale
//   bar, each aircraft turned to its heading with marking, altitude and speed, a trail
//   and a 30 s leader; routes and holds of the exercise from /overlay.json.
// - Between updates every aircraft is dead reckoned (velocity, heading rate) at the
//   display's frame rate; a frozen one is not.
"use strict";
(() => {
  const R_EARTH = 6371008.8;
  const FT = 0.3048;
  const KT = 1852 / 3600;
  const DEG = Math.PI / 180;
  const TRAIL_S = 240;
  const FORCE_COLOURS = { 1: "#4cc3ff", 2: "#ff5d6c", 3: "#3ddc97" };

  const state = {
    conn: "connecting",
    aircraft: new Map(),
    selected: null,
    overlay: null,
    view: { lat0: null, lon0: null, mPerPx: 60, userMoved: false },
    follow: false,
    trails: true,
    updates: 0,
    rate: 0,
    sim: null,
    statusNext: 0,
    seq: 1,
    retryMs: 1000,
    ws: null,
    connects: 0,
    acks: [],
  };
  window.aerofedView = state;

  const $ = (id) => document.getElementById(id);
  const canvas = $("map");
  const ctx = canvas.getContext("2d");

  // ---------------------------------------------------------------- messages
  function log(text, cls) {
    const d = document.createElement("div");
    const t = new Date();
    d.textContent = t.toISOString().slice(11, 19) + "  " + text;
    if (cls) d.className = cls;
    const box = $("log");
    box.insertBefore(d, box.firstChild);
    while (box.childNodes.length > 200) box.removeChild(box.lastChild);
  }

  function send(msg) {
    if (state.ws && state.ws.readyState === WebSocket.OPEN) {
      state.ws.send(JSON.stringify(msg));
      return true;
    }
    log("not connected: " + msg.MessageKind + " not sent", "err");
    return false;
  }

  function setConn(s, detail) {
    state.conn = s;
    const b = $("conn");
    b.className = "badge " + s;
    b.textContent = detail ? s + " · " + detail : s;
  }

  function connect() {
    setConn("connecting");
    const ws = new WebSocket("ws://" + location.host + "/weblvc");
    state.ws = ws;
    $("endpoint").textContent = "ws://" + location.host + "/weblvc";
    ws.onopen = () => {
      state.connects += 1;
      state.retryMs = 1000;
      state.aircraft.clear();
      state.statusNext = 0;
      setConn("open");
      ws.send(JSON.stringify({
        MessageKind: "Connect",
        ClientName: "aerofed live view",
        WebLVCVersion: 1.0,
        Messages: [
          { MessageKind: "Configure", TimestampFormat: 2,
            CoordinateReferenceSystem: "urn:ogc:def:crs:EPSG::4326" },
          { MessageKind: "SubscribeObject", ObjectType: "WebLVC:PhysicalEntity" },
          { MessageKind: "SubscribeInteraction", InteractionType: "aerofed:Acknowledge" },
          { MessageKind: "SubscribeInteraction", InteractionType: "aerofed:AutopilotCommand" },
        ],
      }));
      loadOverlay();
    };
    ws.onmessage = (ev) => {
      let m;
      try {
        m = JSON.parse(ev.data);
      } catch (e) {
        log("the gateway sent something that is not JSON", "err");
        return;
      }
      handle(m);
    };
    ws.onclose = (ev) => {
      if (state.ws !== ws) return;
      const secs = Math.round(state.retryMs / 1000);
      setConn("closed", "retry in " + secs + " s");
      log("connection closed (" + ev.code + (ev.reason ? " " + ev.reason : "") + ")", "err");
      setTimeout(connect, state.retryMs);
      state.retryMs = Math.min(state.retryMs * 2, 5000);
    };
  }

  function handle(m) {
    switch (m.MessageKind) {
      case "ConnectResponse":
        log(m.Connected ? "connected to the WebLVC gateway" : "connection refused", m.Connected ? "ok" : "err");
        break;
      case "ConfigureResponse":
        for (const [k, v] of Object.entries(m)) {
          if (k !== "MessageKind" && v !== true) log("setting " + k + " not accepted", "err");
        }
        break;
      case "AttributeUpdate":
        update(m);
        break;
      case "ObjectDeleted":
        state.aircraft.delete(m.ObjectName);
        if (state.selected === m.ObjectName) select(null);
        break;
      case "Interaction":
        interaction(m);
        break;
      case "StatusLogResponse":
        for (const e of m.Status || []) {
          if (e.Index >= state.statusNext) {
            log(e.Message, "err");
            state.statusNext = e.Index + 1;
          }
        }
        break;
      default:
        break;
    }
  }

  const ACK_RESPONSES = ["Other", "AbleToComply", "UnableToComply", "PendingOperatorAction"];
  function interaction(m) {
    if (m.InteractionType === "aerofed:Acknowledge") {
      const who = m.OriginatingEntity;
      const a = state.aircraft.get(who);
      const r = ACK_RESPONSES[m.ResponseFlag] || String(m.ResponseFlag);
      state.acks.push(m);
      log("acknowledged by " + (a ? a.marking : who) + ": request " + m.RequestId + " " + r,
        m.ResponseFlag === 1 ? "ok" : "err");
    } else if (m.InteractionType === "aerofed:AutopilotCommand") {
      const a = state.aircraft.get(m.Target);
      log("autopilot command to " + (a ? a.marking : m.Target) + " by another federate: hdg " +
        Math.round(m.HeadingTrueRad / DEG) + "°, " + Math.round(m.AltMslM / FT) + " ft");
    }
  }

  function wrapPi(x) {
    while (x > Math.PI) x -= 2 * Math.PI;
    while (x < -Math.PI) x += 2 * Math.PI;
    return x;
  }

  function update(m) {
    const now = performance.now();
    let a = state.aircraft.get(m.ObjectName);
    if (!a) {
      a = { name: m.ObjectName, marking: m.ObjectName, force: 0, frozen: false, trail: [],
        rate: 0, t: null, tas: null, altMsl: null };
      state.aircraft.set(m.ObjectName, a);
    }
    if (m.Marking !== undefined) a.marking = m.Marking || m.ObjectName;
    if (m.ForceIdentifier !== undefined) a.force = m.ForceIdentifier;
    if (m.IsFrozen !== undefined) a.frozen = m.IsFrozen;
    if (m["aerofed:TrueAirspeed"] !== undefined) a.tas = m["aerofed:TrueAirspeed"];
    if (m["aerofed:AltitudeMsl"] !== undefined) a.altMsl = m["aerofed:AltitudeMsl"];
    const c = m.Coordinates;
    if (c) {
      const [lat, lon, h] = c.WorldLocation;
      const [vn, ve, vd] = c.VelocityVector;
      const hdg = c.Orientation[0];
      if (a.t !== null) {
        const dt = (now - a.t) / 1000;
        if (dt > 0.005 && dt < 2 && !a.frozen) {
          const r = wrapPi(hdg - a.hdg) / dt;
          a.rate = 0.7 * a.rate + 0.3 * Math.max(-0.5, Math.min(0.5, r));
        }
      }
      Object.assign(a, { lat, lon, h, vn, ve, vd, hdg, pitch: c.Orientation[1], roll: c.Orientation[2], t: now });
      const last = a.trail[a.trail.length - 1];
      if (!last || now - last.t > 500) a.trail.push({ lat, lon, t: now });
      while (a.trail.length && now - a.trail[0].t > TRAIL_S * 1000) a.trail.shift();
    }
    if (typeof m.Timestamp === "number") {
      if (!state.sim || m.Timestamp > state.sim.ms) state.sim = { ms: m.Timestamp, at: now };
    }
    state.updates += 1;
    if (state.view.lat0 === null && a.t !== null) fit();
  }

  // Dead reckoning to the display's time.
  function pose(a, now) {
    const dt = a.frozen ? 0 : Math.max(0, Math.min((now - a.t) / 1000, 3));
    const r = R_EARTH + (a.h || 0);
    const lat = a.lat + (a.vn * dt / r) / DEG;
    const lon = a.lon + (a.ve * dt / (r * Math.cos(a.lat * DEG))) / DEG;
    return { lat, lon, h: a.h - a.vd * dt, hdg: a.hdg + a.rate * dt };
  }

  function derived(a) {
    const alt = a.altMsl !== null ? a.altMsl : a.h;
    const gs = Math.hypot(a.vn, a.ve);
    return {
      altFt: alt / FT,
      kt: (a.tas !== null ? a.tas : gs) / KT,
      hdgDeg: ((a.hdg / DEG) % 360 + 360) % 360,
      vsFpm: -a.vd / FT * 60,
    };
  }

  // ---------------------------------------------------------------- overlay
  function loadOverlay() {
    fetch("/overlay.json").then((r) => r.json()).then((o) => {
      state.overlay = o;
      if (!state.view.userMoved) fit();
    }).catch(() => log("no route overlay from the gateway", "err"));
  }

  // ---------------------------------------------------------------- projection
  function project(lat, lon) {
    const v = state.view;
    const x = (lon - v.lon0) * DEG * Math.cos(v.lat0 * DEG) * R_EARTH / v.mPerPx;
    const y = (lat - v.lat0) * DEG * R_EARTH / v.mPerPx;
    return [canvas.clientWidth / 2 + x, canvas.clientHeight / 2 - y];
  }
  function unproject(px, py) {
    const v = state.view;
    const y = (canvas.clientHeight / 2 - py) * v.mPerPx;
    const x = (px - canvas.clientWidth / 2) * v.mPerPx;
    return [v.lat0 + y / R_EARTH / DEG, v.lon0 + x / (R_EARTH * Math.cos(v.lat0 * DEG)) / DEG];
  }

  function overlayPoints() {
    const pts = [];
    const o = state.overlay || {};
    for (const r of o.routes || []) for (const w of r.waypoints || []) pts.push([w.lat, w.lon]);
    for (const h of o.holds || []) pts.push([h.lat, h.lon]);
    return pts;
  }

  function fit() {
    const pts = overlayPoints();
    const now = performance.now();
    for (const a of state.aircraft.values()) if (a.t !== null) { const p = pose(a, now); pts.push([p.lat, p.lon]); }
    if (!pts.length) return;
    let [la0, la1, lo0, lo1] = [90, -90, 180, -180];
    for (const [la, lo] of pts) {
      la0 = Math.min(la0, la); la1 = Math.max(la1, la); lo0 = Math.min(lo0, lo); lo1 = Math.max(lo1, lo);
    }
    const v = state.view;
    v.lat0 = (la0 + la1) / 2;
    v.lon0 = (lo0 + lo1) / 2;
    const spanY = (la1 - la0) * DEG * R_EARTH;
    const spanX = (lo1 - lo0) * DEG * R_EARTH * Math.cos(v.lat0 * DEG);
    const w = Math.max(canvas.clientWidth, 200), hgt = Math.max(canvas.clientHeight, 200);
    v.mPerPx = Math.max(spanX / (w * 0.75), spanY / (hgt * 0.75), 15);
  }

  // ---------------------------------------------------------------- drawing
  function niceStep(target, steps) {
    for (const s of steps) if (s >= target) return s;
    return steps[steps.length - 1];
  }

  function fmtLat(v, dp) { return Math.abs(v).toFixed(dp) + "°" + (v >= 0 ? "N" : "S"); }
  function fmtLon(v, dp) { return Math.abs(v).toFixed(dp) + "°" + (v >= 0 ? "E" : "W"); }

  function drawGraticule(W, H) {
    const v = state.view;
    const degPerPx = v.mPerPx / (R_EARTH * DEG);
    const step = niceStep(degPerPx * 110, [0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.25, 0.5, 1, 2, 5, 10, 15, 30]);
    const dp = Math.max(0, Math.ceil(-Math.log10(step) + 0.01));
    const [latTop, lonLeft] = unproject(0, 0);
    const [latBot, lonRight] = unproject(W, H);
    ctx.strokeStyle = "#1b2842";
    ctx.lineWidth = 1;
    ctx.fillStyle = "#5d7396";
    ctx.font = "11px ui-monospace, 'DejaVu Sans Mono', monospace";
    ctx.beginPath();
    for (let la = Math.floor(latBot / step) * step; la <= latTop + step; la += step) {
      const [, y] = project(la, v.lon0);
      ctx.moveTo(0, y); ctx.lineTo(W, y);
    }
    const lonStep = step;
    for (let lo = Math.floor(lonLeft / lonStep) * lonStep; lo <= lonRight + lonStep; lo += lonStep) {
      const [x] = project(v.lat0, lo);
      ctx.moveTo(x, 0); ctx.lineTo(x, H);
    }
    ctx.stroke();
    for (let la = Math.floor(latBot / step) * step; la <= latTop + step; la += step) {
      const [, y] = project(la, v.lon0);
      if (y > 14 && y < H - 30) ctx.fillText(fmtLat(la, dp), 6, y - 3);
    }
    for (let lo = Math.floor(lonLeft / lonStep) * lonStep; lo <= lonRight + lonStep; lo += lonStep) {
      const [x] = project(v.lat0, lo);
      if (x > 90 && x < W - 60) ctx.fillText(fmtLon(lo, dp), x + 3, H - 6);
    }
  }

  function drawScale(W, H) {
    const v = state.view;
    const target = v.mPerPx * 140;
    const nice = niceStep(target, [50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000, 50000, 100000, 200000, 500000, 1000000]);
    const px = nice / v.mPerPx;
    const x0 = 16, y0 = H - 34;
    ctx.strokeStyle = "#c9d6ea";
    ctx.fillStyle = "#c9d6ea";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(x0, y0 - 5); ctx.lineTo(x0, y0); ctx.lineTo(x0 + px, y0); ctx.lineTo(x0 + px, y0 - 5);
    ctx.stroke();
    ctx.font = "11px ui-monospace, 'DejaVu Sans Mono', monospace";
    const label = nice >= 1000 ? (nice / 1000) + " km" : nice + " m";
    ctx.fillText(label + "  (" + (nice / 1852).toFixed(nice < 1852 ? 2 : 1) + " NM)", x0, y0 - 9);
    // North arrow.
    const nx = W - 30, ny = 50;
    ctx.beginPath();
    ctx.moveTo(nx, ny - 18); ctx.lineTo(nx + 7, ny); ctx.lineTo(nx, ny - 5); ctx.lineTo(nx - 7, ny);
    ctx.closePath();
    ctx.fill();
    ctx.fillText("N", nx - 4, ny + 14);
  }

  function drawOverlay() {
    const o = state.overlay;
    if (!o) return;
    ctx.lineWidth = 1.5;
    ctx.font = "11px system-ui, 'DejaVu Sans', sans-serif";
    for (const r of o.routes || []) {
      const pts = (r.waypoints || []).map((w) => project(w.lat, w.lon));
      if (!pts.length) continue;
      ctx.strokeStyle = "rgba(255, 209, 102, 0.55)";
      ctx.setLineDash([8, 6]);
      ctx.beginPath();
      pts.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
      if (r.closed) ctx.closePath();
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.fillStyle = "#ffd166";
      (r.waypoints || []).forEach((w, i) => {
        const [x, y] = pts[i];
        ctx.beginPath();
        ctx.moveTo(x, y - 5); ctx.lineTo(x + 4.5, y + 3.5); ctx.lineTo(x - 4.5, y + 3.5); ctx.closePath();
        ctx.stroke();
        ctx.fillText(w.name, x + 7, y - 5);
      });
    }
    for (const h of o.holds || []) drawHold(h);
  }

  // A racetrack: inbound leg ends at the fix, turns to the given side.
  function drawHold(h) {
    const v = state.view;
    const rPx = h.radius_m / v.mPerPx;
    const legPx = h.leg_m / v.mPerPx;
    const [fx, fy] = project(h.lat, h.lon);
    const crs = h.inbound_deg * DEG;
    const side = h.right ? 1 : -1;
    ctx.save();
    ctx.translate(fx, fy);
    ctx.rotate(crs);
    // Local frame: inbound along -y (up), fix at the origin, outbound side to +x for right turns.
    ctx.strokeStyle = "rgba(199, 146, 234, 0.75)";
    ctx.setLineDash([6, 5]);
    ctx.beginPath();
    ctx.moveTo(0, legPx);
    ctx.lineTo(0, 0);
    if (side > 0) {
      ctx.arc(rPx, 0, rPx, Math.PI, 0, false);
      ctx.lineTo(2 * rPx, legPx);
      ctx.arc(rPx, legPx, rPx, 0, Math.PI, false);
    } else {
      ctx.arc(-rPx, 0, rPx, 0, Math.PI, true);
      ctx.lineTo(-2 * rPx, legPx);
      ctx.arc(-rPx, legPx, rPx, Math.PI, 0, true);
    }
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.restore();
    ctx.fillStyle = "#c792ea";
    ctx.beginPath();
    ctx.arc(fx, fy, 3, 0, 2 * Math.PI);
    ctx.fill();
    ctx.fillText(h.name, fx + 6, fy + 12);
  }

  function aircraftPath() {
    const p = new Path2D();
    p.moveTo(0, -11); p.lineTo(1.6, -4); p.lineTo(10, 1); p.lineTo(10, 3); p.lineTo(1.6, 0.5);
    p.lineTo(1.2, 6.5); p.lineTo(4, 9); p.lineTo(4, 10.5); p.lineTo(0, 9.5); p.lineTo(-4, 10.5);
    p.lineTo(-4, 9); p.lineTo(-1.2, 6.5); p.lineTo(-1.6, 0.5); p.lineTo(-10, 3); p.lineTo(-10, 1);
    p.lineTo(-1.6, -4); p.closePath();
    return p;
  }
  const PLANE = aircraftPath();

  // Label boxes placed this frame: a label that would overlap one is moved down
  // (stacked aircraft in a hold get readable labels with a leader line).
  let placed = [];
  function placeLabel(x, y, w, h) {
    let dy = 0;
    for (let i = 0; i < 10; i++) {
      const b = { x: x + 18, y: y - 16 + dy, w, h };
      if (!placed.some((p) => b.x < p.x + p.w && p.x < b.x + b.w && b.y < p.y + p.h && p.y < b.y + b.h)) {
        placed.push(b);
        return dy;
      }
      dy += h + 1;
    }
    placed.push({ x: x + 18, y: y - 16 + dy, w, h });
    return dy;
  }

  function drawAircraft(now) {
    const v = state.view;
    placed = [];
    const labels = [];
    for (const a of state.aircraft.values()) {
      if (a.t === null) continue;
      const colour = FORCE_COLOURS[a.force] || "#ffd166";
      const p = pose(a, now);
      const [x, y] = project(p.lat, p.lon);
      if (state.trails && a.trail.length > 1) {
        ctx.lineWidth = 1.5;
        for (let i = 1; i < a.trail.length; i++) {
          const age = (now - a.trail[i].t) / (TRAIL_S * 1000);
          ctx.strokeStyle = "rgba(120, 170, 230," + (0.55 * (1 - age)).toFixed(3) + ")";
          const [x0, y0] = project(a.trail[i - 1].lat, a.trail[i - 1].lon);
          const [x1, y1] = project(a.trail[i].lat, a.trail[i].lon);
          ctx.beginPath(); ctx.moveTo(x0, y0); ctx.lineTo(x1, y1); ctx.stroke();
        }
        const [lx, ly] = project(a.trail[a.trail.length - 1].lat, a.trail[a.trail.length - 1].lon);
        ctx.strokeStyle = "rgba(120, 170, 230, 0.55)";
        ctx.beginPath(); ctx.moveTo(lx, ly); ctx.lineTo(x, y); ctx.stroke();
      }
      if (!a.frozen) {
        // 30 s leader along the ground track.
        const lead = 30;
        const dx = a.ve * lead / v.mPerPx, dy = -a.vn * lead / v.mPerPx;
        ctx.strokeStyle = colour;
        ctx.globalAlpha = 0.6;
        ctx.lineWidth = 1;
        ctx.beginPath(); ctx.moveTo(x, y); ctx.lineTo(x + dx, y + dy); ctx.stroke();
        ctx.globalAlpha = 1;
      }
      ctx.save();
      ctx.translate(x, y);
      ctx.rotate(p.hdg);
      ctx.scale(1.45, 1.45);
      ctx.fillStyle = colour;
      ctx.strokeStyle = "#0b1220";
      ctx.lineWidth = 0.8;
      ctx.fill(PLANE);
      ctx.stroke(PLANE);
      ctx.restore();
      if (state.selected === a.name) {
        ctx.strokeStyle = "#ffffff";
        ctx.lineWidth = 1.5;
        ctx.beginPath(); ctx.arc(x, y, 21, 0, 2 * Math.PI); ctx.stroke();
      }
      if (a.frozen) {
        ctx.strokeStyle = "#ffb547";
        ctx.setLineDash([3, 3]);
        ctx.beginPath(); ctx.arc(x, y, 25, 0, 2 * Math.PI); ctx.stroke();
        ctx.setLineDash([]);
      }
      labels.push({ a, x, y });
    }
    // Labels after every symbol, the selected aircraft's first.
    labels.sort((p, q) => (q.a.name === state.selected) - (p.a.name === state.selected) || q.a.h - p.a.h);
    for (const { a, x, y } of labels) {
      const d = derived(a);
      const alt = d.altFt >= 18000 ? "FL" + String(Math.round(d.altFt / 100)).padStart(3, "0")
        : Math.round(d.altFt / 10) * 10 + " ft";
      const line2 = alt + "  " + Math.round(d.kt) + " kt" + (a.frozen ? "  FRZ" : "");
      ctx.font = "11px ui-monospace, 'DejaVu Sans Mono', monospace";
      const w = Math.max(ctx.measureText(line2).width, a.marking.length * 8) + 6;
      const dy = placeLabel(x, y, w, 27);
      if (dy > 0) {
        ctx.strokeStyle = "rgba(159, 179, 209, 0.45)";
        ctx.lineWidth = 1;
        ctx.beginPath(); ctx.moveTo(x + 8, y + 4); ctx.lineTo(x + 18, y - 4 + dy); ctx.stroke();
      }
      ctx.fillStyle = "rgba(10, 20, 36, 0.7)";
      ctx.fillRect(x + 18, y - 16 + dy, w, 27);
      ctx.fillStyle = a.name === state.selected ? "#ffffff" : "#e6eefb";
      ctx.font = "600 12px system-ui, 'DejaVu Sans', sans-serif";
      ctx.fillText(a.marking, x + 21, y - 4 + dy);
      ctx.font = "11px ui-monospace, 'DejaVu Sans Mono', monospace";
      ctx.fillStyle = "#9fb3d1";
      ctx.fillText(line2, x + 21, y + 8 + dy);
    }
  }

  function resize() {
    const dpr = window.devicePixelRatio || 1;
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
      canvas.width = Math.round(w * dpr);
      canvas.height = Math.round(h * dpr);
    }
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  }

  function frame() {
    resize();
    const W = canvas.clientWidth, H = canvas.clientHeight;
    const now = performance.now();
    ctx.fillStyle = "#0a1424";
    ctx.fillRect(0, 0, W, H);
    if (state.follow && state.selected) {
      const a = state.aircraft.get(state.selected);
      if (a && a.t !== null) { const p = pose(a, now); state.view.lat0 = p.lat; state.view.lon0 = p.lon; }
    }
    if (state.view.lat0 !== null) {
      drawGraticule(W, H);
      drawOverlay();
      drawAircraft(now);
      drawScale(W, H);
    } else {
      ctx.fillStyle = "#5d7396";
      ctx.font = "14px system-ui, 'DejaVu Sans', sans-serif";
      ctx.fillText("waiting for aircraft…", W / 2 - 70, H / 2);
    }
    requestAnimationFrame(frame);
  }

  // ---------------------------------------------------------------- table and commands
  function renderTable() {
    const rows = $("rows");
    const list = [...state.aircraft.values()].filter((a) => a.t !== null)
      .sort((p, q) => p.marking.localeCompare(q.marking));
    const html = [];
    for (const a of list) {
      const d = derived(a);
      const sel = state.selected === a.name ? " class=\"sel\"" : "";
      html.push("<tr data-name=\"" + a.name + "\"" + sel + "><td>" + escapeHtml(a.marking) + "</td><td>" + a.name +
        "</td><td>" + Math.round(d.altFt) + "</td><td>" + Math.round(d.kt) + "</td><td>" +
        String(Math.round(d.hdgDeg) % 360).padStart(3, "0") + "</td><td>" + Math.round(d.vsFpm) +
        "</td><td" + (a.frozen ? " class=\"frozen\">yes" : ">–") + "</td></tr>");
    }
    rows.innerHTML = html.join("");
    $("count").textContent = String(list.length);
    if (state.sim) {
      const t = new Date(state.sim.ms + (performance.now() - state.sim.at));
      $("simtime").textContent = t.toISOString().slice(11, 19) + "Z";
    }
    const sel = state.selected && state.aircraft.get(state.selected);
    for (const id of ["send", "freeze", "resume"]) $(id).disabled = !sel || state.conn !== "open";
    if (sel) {
      $("who").innerHTML = escapeHtml(sel.marking) + " <span class=\"dim\">" + sel.name +
        (sel.frozen ? " · frozen" : "") + "</span>";
    }
  }

  function escapeHtml(s) {
    return String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", "\"": "&quot;" }[c]));
  }

  function select(name) {
    state.selected = name;
    const a = name && state.aircraft.get(name);
    if (!a) {
      $("who").innerHTML = "no aircraft selected <span class=\"dim\">(click one on the map or in the table)</span>";
      return;
    }
    const d = derived(a);
    $("hdg").value = Math.round(d.hdgDeg) % 360;
    $("alt").value = Math.round(d.altFt / 100) * 100;
    $("spd").value = Math.round(d.kt);
    renderTable();
  }

  function askStatus() {
    setTimeout(() => send({ MessageKind: "StatusLogRequest", Offset: state.statusNext }), 400);
  }

  function sendAutopilot() {
    const a = state.selected && state.aircraft.get(state.selected);
    if (!a) return;
    const hdg = Number($("hdg").value), alt = Number($("alt").value), spd = Number($("spd").value);
    if (![hdg, alt, spd].every(Number.isFinite)) {
      log("heading, altitude and speed must be numbers", "err");
      return;
    }
    const rad = ((hdg % 360) + 360) % 360 * DEG;
    const ok = send({
      MessageKind: "Interaction", InteractionType: "aerofed:AutopilotCommand",
      Target: a.name, SequenceNumber: state.seq++,
      HeadingEngaged: true, HeadingTrueRad: rad,
      AltitudeEngaged: true, AltMslM: alt * FT,
      AirspeedEngaged: true, AirspeedKind: 0, AirspeedMps: spd * KT,
    });
    if (ok) log("autopilot to " + a.marking + ": heading " + hdg + "°, " + alt + " ft, " + spd + " KTAS");
    askStatus();
  }

  function sendFreeze(freeze) {
    const a = state.selected && state.aircraft.get(state.selected);
    if (!a) return;
    const msg = freeze
      ? { MessageKind: "Interaction", InteractionType: "WebLVC:StopFreeze", ReceivingEntity: a.name,
          Reason: 1, ReflectValues: true, UpdateAttributes: true }
      : { MessageKind: "Interaction", InteractionType: "WebLVC:StartResume", ReceivingEntity: a.name };
    if (send(msg)) log((freeze ? "freeze " : "resume ") + a.marking);
    askStatus();
  }

  // ---------------------------------------------------------------- input
  let drag = null;
  canvas.addEventListener("mousedown", (e) => { drag = { x: e.offsetX, y: e.offsetY, moved: false }; });
  window.addEventListener("mouseup", (e) => {
    if (drag && !drag.moved && e.target === canvas) pick(e.offsetX, e.offsetY);
    drag = null;
    canvas.style.cursor = "grab";
  });
  canvas.addEventListener("mousemove", (e) => {
    if (!drag || state.view.lat0 === null) return;
    const dx = e.offsetX - drag.x, dy = e.offsetY - drag.y;
    if (Math.abs(dx) + Math.abs(dy) > 2) drag.moved = true;
    if (!drag.moved) return;
    canvas.style.cursor = "grabbing";
    const [la, lo] = unproject(canvas.clientWidth / 2 - dx, canvas.clientHeight / 2 - dy);
    state.view.lat0 = la; state.view.lon0 = lo;
    state.view.userMoved = true;
    state.follow = false;
    drag.x = e.offsetX; drag.y = e.offsetY;
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    if (state.view.lat0 === null) return;
    const [la, lo] = unproject(e.offsetX, e.offsetY);
    const k = Math.exp(e.deltaY * 0.0015);
    state.view.mPerPx = Math.max(1, Math.min(state.view.mPerPx * k, 50000));
    const [la2, lo2] = unproject(e.offsetX, e.offsetY);
    state.view.lat0 += la - la2; state.view.lon0 += lo - lo2;
    state.view.userMoved = true;
  }, { passive: false });

  function pick(px, py) {
    const now = performance.now();
    let best = null, bestD = 22;
    for (const a of state.aircraft.values()) {
      if (a.t === null) continue;
      const p = pose(a, now);
      const [x, y] = project(p.lat, p.lon);
      const d = Math.hypot(x - px, y - py);
      if (d < bestD) { best = a.name; bestD = d; }
    }
    if (best) select(best);
  }

  $("rows").addEventListener("click", (e) => {
    const tr = e.target.closest("tr");
    if (tr && tr.dataset.name) select(tr.dataset.name);
  });
  $("send").addEventListener("click", sendAutopilot);
  $("freeze").addEventListener("click", () => sendFreeze(true));
  $("resume").addEventListener("click", () => sendFreeze(false));
  $("fit").addEventListener("click", () => { state.view.userMoved = false; state.follow = false; fit(); });
  $("follow").addEventListener("click", () => { state.follow = !state.follow; });
  $("trails").addEventListener("click", () => { state.trails = !state.trails; });

  setInterval(() => {
    state.rate = state.updates;
    state.updates = 0;
    $("rate").textContent = String(state.rate);
  }, 1000);
  setInterval(renderTable, 250);
  connect();
  requestAnimationFrame(frame);
})();
