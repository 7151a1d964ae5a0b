// The explorer's page: one WebSocket to the server; controls send key changes, the image
// follows (interactive frames while dragging, the exact frame when the input rests).
import { buildControls, setValues, showError, clearError } from "./controls.js";

const token = document.body.dataset.token;
const pageId = document.body.dataset.page;
const view = document.getElementById("view");
const controlsRoot = document.getElementById("controls");
const explainBox = document.getElementById("explain");
const status = document.getElementById("status");
let socket = null;
let seq = 0;              // the number of the last message sent
let scene = null;         // the last description
let shownUrl = null;

function send(message) {
  if (!socket || socket.readyState !== WebSocket.OPEN) return;
  seq += 1;
  view.dataset.state = "busy";
  socket.send(JSON.stringify({ ...message, seq }));
}

const setKey = (key, value, mode) => send({ type: "set", key, value, mode });

function settle(message) {
  if (message.idle && message.ack === seq) view.dataset.state = "idle";
}

const lightTool = {
  add() {
    const box = document.createElement("div");
    box.className = "light-tools";
    const kind = document.createElement("select");
    kind.id = "light-type";
    for (const t of ["point", "directional", "spot", "area", "ambient"]) kind.append(new Option(t, t));
    const button = Object.assign(document.createElement("button"), { type: "button", id: "add-light", textContent: "Add a light" });
    button.addEventListener("click", () => send({ type: "add_light", light: kind.value }));
    box.append(kind, button);
    return box;
  },
  remove(index) {
    const button = Object.assign(document.createElement("button"), { type: "button", textContent: `Remove lights[${index}]` });
    button.className = "remove-light";
    button.dataset.index = index;
    button.addEventListener("click", () => send({ type: "remove_light", index }));
    return button;
  },
};

function describe(message) {
  scene = message;
  document.getElementById("source").textContent = message.name || message.source;
  buildControls(controlsRoot, message, setKey, lightTool);
  view.style.width = `${message.width}px`;
  const presets = document.getElementById("presets");
  if (presets.options.length === 1) for (const name of message.presets) presets.append(new Option(name, name));
  const display = document.getElementById("display");
  if (!display.options.length) for (const name of message.displays) display.append(new Option(name, name));
  const compare = document.getElementById("compare-key");
  if (compare.options.length === 1) for (const key of message.compare_keys) compare.append(new Option(key, key));
}

const COMPARE_VALUES = {
  "render.shading": ["flat", "gouraud", "phong"], "render.reflection": ["phong", "blinn-phong"],
  "render.perspective_correct": [false, true], "render.two_sided": [false, true],
  "camera.projection": ["perspective", "orthographic"],
};

function showFrame(buffer) {
  window.ombrageFrameArrived = performance.now();       // for benchmarks/explore_latency.py
  const length = new DataView(buffer).getUint32(0);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 4, length)));
  window.ombrageLastHeader = header;
  const blob = new Blob([new Uint8Array(buffer, 4 + length)], { type: header.mime });
  const url = URL.createObjectURL(blob);
  view.onload = () => {
    if (shownUrl) URL.revokeObjectURL(shownUrl);
    shownUrl = url;
    view.dataset.frame = String(Number(view.dataset.frame) + 1);
    view.dataset.mode = header.mode;
    view.dataset.display = header.display;
    settle(header);
  };
  const scale = scene ? scene.height / header.height : 1;
  view.style.width = `${Math.round(header.width * scale)}px`;
  view.style.height = `${scene ? scene.height : header.height}px`;
  view.dataset.panels = header.panels;
  const labels = document.getElementById("compare-labels");
  labels.replaceChildren(...(header.labels || []).map((t) => Object.assign(document.createElement("span"), { textContent: t })));
  view.src = url;
}

function explainPanel(message) {
  explainBox.replaceChildren();
  const title = document.createElement("h2");
  title.textContent = `Pixel (${message.x}, ${message.y})${message.panel ? " of " + message.panel : ""}: colour ` +
    message.record.color.map((v) => v.toFixed(4)).join(", ");
  const pre = document.createElement("pre");
  pre.textContent = message.lines.join("\n");
  explainBox.append(title, pre);
  explainBox.dataset.x = message.x;
  explainBox.dataset.y = message.y;
  explainBox.dataset.color = JSON.stringify(message.record.color);
  explainBox.dataset.total = JSON.stringify(message.record.total);
}

function receive(event) {
  if (event.data instanceof ArrayBuffer) return showFrame(event.data);
  const message = JSON.parse(event.data);
  if (message.type === "scene") describe(message);
  else if (message.type === "values") setValues(controlsRoot, message.values);
  else if (message.type === "ok") { clearError(controlsRoot, message.key); status.textContent = ""; }
  else if (message.type === "error") {
    const text = message.where && message.where !== message.key ? `${message.where}: ${message.message}` : message.message;
    if (!showError(controlsRoot, message.key, text)) status.textContent = `${message.key}: ${text}`;
  } else if (message.type === "explain") explainPanel(message);
  settle(message);
}

function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  socket = new WebSocket(`${scheme}://${location.host}/ws?token=${encodeURIComponent(token)}&page=${pageId}`);
  socket.binaryType = "arraybuffer";
  socket.addEventListener("message", receive);
  socket.addEventListener("close", () => { status.textContent = "disconnected from the server"; });
}

// orbit (drag), zoom (wheel), explain (click)
let drag = null;
let queued = null;
function flushOrbit() {
  if (queued) send({ type: "orbit", dx: queued.dx, dy: queued.dy, mode: "interactive" });
  queued = null;
}
view.addEventListener("pointerdown", (e) => {
  drag = { x: e.clientX, y: e.clientY, moved: 0 };
  view.setPointerCapture(e.pointerId);
  e.preventDefault();
});
view.addEventListener("pointermove", (e) => {
  if (!drag) return;
  const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  drag.x = e.clientX; drag.y = e.clientY;
  drag.moved += Math.abs(dx) + Math.abs(dy);
  if (drag.moved < 3) return;
  if (!queued) { queued = { dx: 0, dy: 0 }; requestAnimationFrame(flushOrbit); }
  queued.dx += dx; queued.dy += dy;
});
view.addEventListener("pointerup", (e) => {
  if (!drag) return;
  const click = drag.moved < 3;
  drag = null;
  if (click) {
    const box = view.getBoundingClientRect();
    const width = scene ? scene.width * Number(view.dataset.panels || 1) + 4 * (Number(view.dataset.panels || 1) - 1) : view.naturalWidth;
    const x = Math.floor((e.clientX - box.left) / box.width * width);
    const y = Math.floor((e.clientY - box.top) / box.height * (scene ? scene.height : view.naturalHeight));
    send({ type: "explain", x, y });
  } else {
    flushOrbit();
    send({ type: "render", mode: "exact" });
  }
});
let wheelTimer = null;
view.addEventListener("wheel", (e) => {
  e.preventDefault();
  send({ type: "zoom", factor: Math.exp(e.deltaY * 0.001), mode: "interactive" });
  clearTimeout(wheelTimer);
  wheelTimer = setTimeout(() => send({ type: "render", mode: "exact" }), 200);
}, { passive: false });

document.getElementById("display").addEventListener("change", (e) => send({ type: "display", value: e.target.value }));
document.getElementById("presets").addEventListener("change", (e) => {
  if (e.target.value) send({ type: "preset", name: e.target.value }); else send({ type: "reset" });
});
document.getElementById("reset").addEventListener("click", () => send({ type: "reset" }));
document.getElementById("compare-key").addEventListener("change", (e) => {
  const key = e.target.value;
  document.getElementById("compare-values").textContent = key ? COMPARE_VALUES[key].join(" | ") : "";
  send(key ? { type: "compare", key, values: COMPARE_VALUES[key] } : { type: "compare", key: null });
});

connect();
