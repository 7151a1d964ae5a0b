// The controls of a scene, built from the server's description: one element per key
// with name = the key's path (a vector: one per component, PATH[k]); a numeric key gets
// a slider to drag and a number box to type in, both with that name.

const el = (tag, props = {}, children = []) => {
  const node = Object.assign(document.createElement(tag), props);
  for (const child of children) node.append(child);
  return node;
};

const hex = (rgb) => "#" + rgb.map((v) => Math.round(Math.min(Math.max(v, 0), 1) * 255)
  .toString(16).padStart(2, "0")).join("");
const fromHex = (text) => [1, 3, 5].map((i) => parseInt(text.slice(i, i + 2), 16) / 255);

function numberPair(name, value, slider, integer, send) {
  const box = el("input", { type: "number", name, step: integer ? "1" : "any" });
  box.value = value ?? "";
  const parts = [];
  if (slider) {
    const range = el("input", { type: "range", name, min: slider[0], max: slider[1], step: slider[2] });
    range.value = value ?? slider[0];
    range.addEventListener("input", () => { box.value = range.value; send(name, Number(range.value), "interactive"); });
    range.addEventListener("change", () => send(name, Number(range.value), "exact"));
    parts.push(range);
  }
  box.addEventListener("change", () => {
    const n = box.value.trim() === "" ? box.value : Number(box.value);
    send(name, Number.isNaN(n) ? box.value : n, "exact");
  });
  parts.push(box);
  return parts;
}

function input(item, send) {
  const { name, kind, value } = item;
  if (kind === "choice") {
    const select = el("select", { name }, item.choices.map((c) => el("option", { value: JSON.stringify(c), textContent: String(c) })));
    select.value = JSON.stringify(value);
    select.addEventListener("change", () => send(name, JSON.parse(select.value), "exact"));
    return [select];
  }
  if (kind === "bool") {
    const box = el("input", { type: "checkbox", name, checked: !!value });
    box.addEventListener("change", () => send(name, box.checked, "exact"));
    return [box];
  }
  if (kind === "number" || kind === "integer") return numberPair(name, value, item.slider, kind === "integer", send);
  if (kind === "vec3" || kind === "color" || (kind === "scale" && Array.isArray(value))) {
    const parts = [];
    if (kind === "color" && value.every((v) => v <= 1)) {
      const picker = el("input", { type: "color", name, value: hex(value) });
      picker.addEventListener("input", () => send(name, fromHex(picker.value), "interactive"));
      picker.addEventListener("change", () => send(name, fromHex(picker.value), "exact"));
      parts.push(picker);
    }
    const grid = el("div", { className: "vector" });
    value.forEach((v, k) => grid.append(...numberPair(`${name}[${k}]`, v, item.slider, false, send)));
    parts.push(grid);
    return parts;
  }
  if (kind === "scale") return numberPair(name, value, item.slider, false, send);
  const text = el("input", { type: "text", name, value: typeof value === "object" && value ? JSON.stringify(value) : value ?? "" });
  text.addEventListener("change", () => send(name, text.value, "exact"));
  return [text];
}

function control(item, send) {
  const error = el("div", { className: "error" });
  error.dataset.for = item.name;
  const row = el("div", { className: "control" });
  row.dataset.key = item.name;
  const label = el("label", { textContent: item.label, title: item.name });
  const value = el("div", { className: "value" });
  if (item.optional && (item.value === null || item.value === undefined)) {
    const add = el("button", { type: "button", textContent: "add", name: item.name });
    add.addEventListener("click", () => send(item.name, item.default, "exact"));
    value.append(add);
  } else if (item.fields) {
    for (const field of item.fields) {
      const sub = control({ ...field, optional: false }, send);
      value.append(sub);
    }
  } else {
    value.append(...input(item, send));
  }
  if (item.optional && item.value !== null && item.value !== undefined) {
    const remove = el("button", { type: "button", textContent: "remove", title: `remove ${item.name}` });
    remove.addEventListener("click", () => send(item.name, null, "exact"));
    value.append(remove);
  }
  row.append(label, value, error);
  return row;
}

export function buildControls(root, description, send, lightTool) {
  root.replaceChildren();
  const byGroup = new Map(description.groups.map((g) => [g, []]));
  for (const item of description.controls) byGroup.get(item.group).push(item);
  for (const [group, items] of byGroup) {
    const box = el("details", { open: group === "render" || group.endsWith("material") || group.startsWith("lights") });
    const title = group.startsWith("lights[") ? `${group} (${items.find((i) => i.label === "type")?.value})` : group;
    box.append(el("summary", { textContent: title }));
    if (group.startsWith("lights[")) box.append(lightTool.remove(Number(group.slice(7, -1))));
    for (const item of items) box.append(control(item, send));
    root.append(box);
  }
  root.append(lightTool.add());
}

export function setValues(root, values) {
  for (const [name, value] of Object.entries(values)) {
    const parts = Array.isArray(value) ? value.map((v, k) => [`${name}[${k}]`, v]) : [[name, value]];
    for (const [key, v] of parts) {
      for (const node of root.querySelectorAll(`[name="${CSS.escape(key)}"]`)) {
        if (node.type === "checkbox") node.checked = !!v;
        else if (node.type !== "color" && node.tagName !== "SELECT" && document.activeElement !== node) node.value = v;
      }
    }
    const picker = root.querySelector(`input[type=color][name="${CSS.escape(name)}"]`);
    if (picker && Array.isArray(value) && value.every((v) => v <= 1)) picker.value = hex(value);
  }
}

export function showError(root, key, message) {
  for (const node of root.querySelectorAll(".error")) {
    if (node.dataset.for === key || (key && key.startsWith(node.dataset.for + "[")) ||
        (key && key.startsWith(node.dataset.for + ".") && !root.querySelector(`.error[data-for="${CSS.escape(key)}"]`))) {
      node.textContent = message;
      return true;
    }
  }
  return false;
}

export function clearError(root, key) {
  for (const node of root.querySelectorAll(".error")) {
    if (node.dataset.for === key || (key && key.startsWith(node.dataset.for))) node.textContent = "";
  }
}
