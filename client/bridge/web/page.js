// The page lugre bridge serves: a client of the Foxglove WebSocket protocol on the same port
// (serverInfo, advertise/unadvertise, subscribe, binary message data), lugre.v1.Sample decoded
// with protobufjs from the schema the channel advertises, x, v, F and l of the chosen sessions
// plotted live with uPlot over a scrolling window of simulation time, stick phases shaded. A
// session ticked (the first one at once) starts with its recent trace: the bridge sends the
// samples lugred's ring holds (its --backfill) before the live ones, in seq order.
import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor";

const WINDOW_S = 10; // simulation seconds shown
const MAX_POINTS = 20000; // per session
const PLOT_HEIGHT = 240; // px
// field, title, colour, and whether it is one of the inputs (shown with the "vp, u" box)
const PLOTS = [
  ["x", "x [m]", "#1f77b4", false],
  ["v", "v [m/s]", "#ff7f0e", false],
  ["friction", "F [N]", "#2ca02c", false],
  ["l", "l [m]", "#9467bd", false],
  ["vp", "vp [m/s]", "#8c564b", true],
  ["u", "u [N]", "#e377c2", true],
];

const $ = (id) => document.getElementById(id);
const channels = new Map(); // id -> {topic, type, checkbox}
const subs = new Map(); // subscription id -> channel id
const panels = new Map(); // channel id -> panel
let nextSub = 1;
let received = 0;
let ws;

// The line beside the title; level 2 (lugred stopped answering, an error) shows in red until
// a later status replaces it (lugred answers again).
function status(text, level = 0) {
  $("status").textContent = text;
  $("status").className = level >= 2 ? "down" : "";
}

function sampleType(ch) {
  const bytes = Uint8Array.from(atob(ch.schema), (c) => c.charCodeAt(0));
  const set = descriptor.FileDescriptorSet.decode(bytes);
  return protobuf.Root.fromDescriptor(set).lookupType(ch.schemaName);
}

// Shades the stick phases of a panel behind the series.
function stickBands(panel) {
  return (u) => {
    const { t, stick } = panel;
    const ctx = u.ctx;
    const top = u.bbox.top, h = u.bbox.height;
    ctx.save();
    ctx.fillStyle = "rgba(192, 57, 43, 0.13)";
    let start = -1;
    for (let i = 0; i <= t.length; i++) {
      const s = i < t.length && stick[i];
      if (s && start < 0) start = i;
      if (!s && start >= 0) {
        const x0 = u.valToPos(t[start], "x", true), x1 = u.valToPos(t[i - 1], "x", true);
        ctx.fillRect(x0, top, Math.max(1, x1 - x0), h);
        start = -1;
      }
    }
    ctx.restore();
  };
}

// "/lugre/session/3: my-controller (paper-fig4)": the topic and what the bridge said of it
function describe(ch) {
  const m = ch.lugre || {};
  const label = m.label ? `: ${m.label}` : "";
  return m.preset ? `${ch.topic}${label} (${m.preset})` : `${ch.topic}${label}`;
}

function makePanel(id, title) {
  const el = document.createElement("div");
  el.className = "panel";
  el.innerHTML = `<h2><span class="title"></span> <span class="phase">–</span> <span class="info"></span></h2><div class="charts"></div>`;
  el.querySelector(".title").textContent = title; // a label is text, never markup
  $("panels").appendChild(el);
  const panel = { el, t: [], seq: [], stick: [], cols: PLOTS.map(() => []), charts: [],
    dirty: false };
  const width = Math.max(360, Math.floor((document.body.clientWidth - 40) / 2));
  for (const [i, [, label, color, input]] of PLOTS.entries()) {
    const div = document.createElement("div");
    if (input) div.className = "input-plot";
    el.querySelector(".charts").appendChild(div);
    panel.charts.push(new uPlot({
      width, height: PLOT_HEIGHT, title: label,
      scales: { x: { time: false } },
      legend: { show: false },
      series: [{ label: "t [s]" }, { label, stroke: color, width: 1.2 }],
      axes: [{ label: "t [s]" }, {}],
      hooks: { drawClear: [stickBands(panel)] },
    }, [[], []], div));
    void i;
  }
  return panel;
}

// A sample this panel holds already (same seq, same time): the bridge sends none twice, this
// keeps it so should one come. A seq or time going back otherwise is a Reset or a restore.
function held(p, s) {
  const n = p.seq.length, k = n - 1 - (p.seq[n - 1] - s.seq);
  return n > 0 && k >= 0 && k < n && p.seq[k] === s.seq && p.t[k] === s.timestamp;
}

function onSample(chId, s) {
  const p = panels.get(chId);
  if (!p || held(p, s)) return;
  if (p.t.length && s.timestamp < p.t[p.t.length - 1]) { // a Reset: start afresh
    p.t.length = 0; p.seq.length = 0; p.stick.length = 0; p.cols.forEach((c) => (c.length = 0));
  }
  p.t.push(s.timestamp);
  p.seq.push(s.seq);
  p.stick.push(s.phase === 1);
  PLOTS.forEach(([f], i) => p.cols[i].push(s[f] || 0));
  p.last = s;
  p.dirty = true;
}

function trim(p) {
  const t = p.t;
  if (!t.length) return;
  const from = t[t.length - 1] - WINDOW_S;
  let k = 0;
  while (k < t.length && (t[k] < from || t.length - k > MAX_POINTS)) k++;
  if (k > 0) {
    t.splice(0, k); p.seq.splice(0, k); p.stick.splice(0, k); p.cols.forEach((c) => c.splice(0, k));
  }
}

function redraw() {
  for (const p of panels.values()) {
    if (!p.dirty) continue;
    p.dirty = false;
    trim(p);
    p.charts.forEach((c, i) => c.setData([p.t, p.cols[i]]));
    const ph = p.el.querySelector(".phase");
    const stick = p.last && p.last.phase === 1;
    ph.textContent = stick ? "STICK" : "SLIP";
    ph.className = `phase ${stick ? "stick" : "slip"}`;
    p.el.querySelector(".info").textContent =
      `t = ${p.last.timestamp.toFixed(3)} s, seq ${p.last.seq}, config v${p.last.config_version}`;
  }
  $("samples").textContent = String(received);
  requestAnimationFrame(redraw);
}

function send(op) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(op));
}

function choose(id, on) {
  const ch = channels.get(id);
  if (on && !ch.sub) {
    ch.sub = nextSub++;
    subs.set(ch.sub, id);
    panels.set(id, makePanel(id, ch.title));
    send({ op: "subscribe", subscriptions: [{ id: ch.sub, channelId: id }] });
  } else if (!on && ch.sub) {
    send({ op: "unsubscribe", subscriptionIds: [ch.sub] });
    subs.delete(ch.sub);
    ch.sub = 0;
    panels.get(id).el.remove();
    panels.delete(id);
  }
}

function advertise(list) {
  for (const c of list) {
    if (channels.has(c.id) || c.schemaName !== "lugre.v1.Sample") continue;
    const label = document.createElement("label");
    label.innerHTML = `<input type="checkbox"> <span></span>`;
    label.querySelector("span").textContent = describe(c);
    const box = label.querySelector("input");
    box.addEventListener("change", () => choose(c.id, box.checked));
    $("sessions").appendChild(label);
    channels.set(c.id, { topic: c.topic, title: describe(c), type: sampleType(c), label, box,
      sub: 0 });
    if (![...channels.values()].some((x) => x.sub)) { // the first session is shown at once
      box.checked = true;
      choose(c.id, true);
    }
  }
}

function unadvertise(ids) {
  for (const id of ids) {
    const ch = channels.get(id);
    if (!ch) continue;
    if (ch.sub) choose(id, false);
    ch.label.remove();
    channels.delete(id);
  }
}

function onBinary(buf) {
  const dv = new DataView(buf);
  if (dv.getUint8(0) !== 0x01) return; // time messages: the plots follow the samples' own times
  const chId = subs.get(dv.getUint32(1, true));
  const ch = chId !== undefined && channels.get(chId);
  if (!ch) return;
  const s = ch.type.toObject(ch.type.decode(new Uint8Array(buf, 13)), { longs: Number, defaults: true });
  received++;
  onSample(chId, s);
}

function connect() {
  ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/`,
    ["foxglove.websocket.v1"]);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => status("connected");
  ws.onclose = () => {
    status("disconnected; retrying…");
    for (const id of [...channels.keys()]) unadvertise([id]);
    setTimeout(connect, 1000);
  };
  ws.onmessage = (ev) => {
    if (typeof ev.data !== "string") return onBinary(ev.data);
    const m = JSON.parse(ev.data);
    if (m.op === "serverInfo") status(`connected to ${m.name}`);
    else if (m.op === "advertise") advertise(m.channels);
    else if (m.op === "unadvertise") unadvertise(m.channelIds);
    else if (m.op === "status") status(m.message, m.level);
  };
}

// the vp and u panels: shown while the header's box is ticked
function showInputs(on) {
  document.body.classList.toggle("show-inputs", on);
}
$("inputs").addEventListener("change", (ev) => showInputs(ev.target.checked));
showInputs($("inputs").checked);

// What the panels hold, for tests and the console: the seqs of session id's samples in order.
window.lugrePage = { seqs: (id) => (panels.has(id) ? [...panels.get(id).seq] : []) };

connect();
requestAnimationFrame(redraw);
