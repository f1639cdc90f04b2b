// The case explorer: a preset's case as a form; on every change the prediction, the stability
// modes and a sweep; a simulation on request. Plain JavaScript against the service's own API.

const DEBOUNCE_MS = 300;
const POLL_MS = 300;
const WATCH_MS = 15 * 60 * 1000; // how long a simulation is watched at most
const SWEEP_POINTS = 101;
const SVG = "image/svg+xml";
const FINISHED = new Set(["succeeded", "failed", "cancelled"]);

const $ = (id) => document.getElementById(id);

/** A problem document (RFC 9457) the service, or the network, answered instead. */
class Problem extends Error {
  constructor(doc) {
    super(doc.detail || doc.title || "Error");
    this.doc = doc;
  }
}

/** Whether an error is only a fetch we abandoned for a newer one. */
const aborted = (error) => error?.name === "AbortError";

/** A request to the service: JSON (or an SVG blob with accept=SVG), else a Problem thrown. */
async function api(path, { method = "GET", body, accept = "application/json", signal } = {}) {
  const headers = { Accept: accept };
  const key = $("api-key").value.trim();
  if (key) headers["X-API-Key"] = key;
  if (body !== undefined) headers["Content-Type"] = "application/json";
  let response;
  try {
    const payload = body === undefined ? undefined : JSON.stringify(body);
    response = await fetch(path, { method, headers, signal, body: payload });
  } catch (error) {
    if (aborted(error)) throw error;
    const detail = `the service did not answer (${error.message}).`;
    throw new Problem({ title: "Network error", detail, request: `${method} ${path}` });
  }
  if (!response.ok) {
    let doc = { title: response.statusText, status: response.status, detail: "(no detail)" };
    // The service's problems are application/problem+json; a proxy's error may be anything.
    if ((response.headers.get("content-type") || "").includes("json")) {
      doc = { ...doc, ...(await response.json().catch(() => ({}))) };
    }
    throw new Problem({ ...doc, request: `${method} ${path}` });
  }
  if (accept === SVG) {
    // Typed explicitly: an <img> shows a blob as SVG only when the blob says so.
    return new Blob([await response.arrayBuffer()], { type: SVG });
  }
  return response.json();
}

// ---------------------------------------------------------------- problems on the page

/** Show a problem in its box (or clear the box with null), and mark the fields it names. */
function showProblem(boxId, error) {
  const box = $(boxId);
  box.replaceChildren();
  box.hidden = !error;
  if (!error) return;
  const doc = error instanceof Problem ? error.doc : { title: "Error", detail: String(error) };
  const head = document.createElement("p");
  head.className = "detail";
  head.textContent = [doc.status, doc.title && `${doc.title}:`, doc.detail]
    .filter(Boolean)
    .join(" ");
  if (doc.request) {
    const request = document.createElement("code");
    request.textContent = `(${doc.request})`;
    head.append(" ", request);
  }
  box.append(head);
  const errors = Array.isArray(doc.errors) ? doc.errors : [];
  for (const item of errors) markInvalid(item.field);
  // The service's detail of a single error is that error: listed again it would only repeat.
  const [only] = errors;
  if (errors.length > 1 || (only && doc.detail !== `${only.field}: ${only.message}`)) {
    const list = document.createElement("ul");
    list.className = "errors";
    for (const item of errors) {
      const li = document.createElement("li");
      const field = document.createElement("code");
      field.textContent = item.field ?? "";
      li.append(field, `: ${item.message ?? ""}`);
      list.append(li);
    }
    box.append(list);
  }
}

/** The inputs of the fields outside the case that the service's errors may name. */
const OTHER_INPUTS = {
  "axes.0.field": ["sweep-field"],
  "axes.0.start": ["sweep-start"],
  "axes.0.stop": ["sweep-stop"],
  "axes.0.start/stop": ["sweep-start", "sweep-stop"], // a range the field's bounds refuse
  "simulation.duration": ["simulation-duration"],
};

/** Mark the input of a field an error names (a sweep's case fields sit under "case."). */
function markInvalid(field) {
  if (!field) return;
  const name = field.replace(/^case\./, "");
  const inputs = OTHER_INPUTS[name]?.map($) ?? [
    document.querySelector(`#case-form [name="${CSS.escape(name)}"]`),
  ];
  for (const input of inputs) input?.setAttribute("aria-invalid", "true");
}

function clearInvalid() {
  for (const input of document.querySelectorAll("[aria-invalid]")) {
    input.removeAttribute("aria-invalid");
  }
}

// ---------------------------------------------------------------- the schema's units

let schemas = {};

/** The JSON Schema of a dotted case field, from /openapi.json (null where unknown). */
function fieldSchema(path) {
  let node = schemas.Case;
  for (const key of path.split(".")) {
    node = objectForm(node);
    node = node?.properties?.[key];
    if (!node) return null;
  }
  return objectForm(node) ?? node;
}

/** A schema with its $ref followed and its non-null alternative taken. */
function objectForm(node) {
  if (!node) return null;
  if (node.$ref) return objectForm(schemas[node.$ref.split("/").pop()]);
  // A field's "X or null" (the Case's own anyOf states its two forms beside its properties).
  if (node.anyOf && !node.properties) {
    const some = node.anyOf.find((s) => s.type !== "null");
    return some ? { ...objectForm(some), description: node.description, unit: node.unit } : null;
  }
  return node;
}

// ---------------------------------------------------------------- the case form

let preset = null; // {name, description, case}

/** The dotted leaves of a nested object: [[path, value], ...]. */
function leaves(value, prefix = "") {
  return Object.entries(value).flatMap(([key, v]) => {
    const path = prefix ? `${prefix}.${key}` : key;
    return isObject(v) ? leaves(v, path) : [[path, v]];
  });
}

/** The form of a preset's case: a fieldset per group, an input per scalar leaf. */
function buildForm(caseBody) {
  const holder = $("case-fields");
  holder.replaceChildren();
  const extra = {};
  const groups = new Map();
  for (const [path, value] of leaves(caseBody)) {
    if (value !== null && typeof value === "object") {
      setPath(extra, path, value); // arrays (wheel.modes) are edited as JSON
      continue;
    }
    const group = path.split(".")[0];
    if (!groups.has(group)) {
      const fieldset = document.createElement("fieldset");
      const legend = document.createElement("legend");
      legend.textContent = group;
      fieldset.append(legend);
      holder.append(fieldset);
      groups.set(group, fieldset);
    }
    groups.get(group).append(fieldRow(path, value));
  }
  $("case-extra").value = Object.keys(extra).length ? JSON.stringify(extra, null, 2) : "";
  listOtherFields(caseBody);
  fillSweepFields();
}

/** One labelled input: a number, or a choice where the schema lists the values. */
function fieldRow(path, value) {
  const schema = fieldSchema(path) ?? {};
  const label = document.createElement("label");
  label.className = "field";
  label.title = schema.description ?? path;
  const name = document.createElement("span");
  name.className = "name";
  name.textContent = path.split(".").slice(1).join(".");
  const unit = document.createElement("span");
  unit.className = "unit";
  unit.textContent = schema.unit ? `[${schema.unit}]` : "";
  let input;
  if (typeof value === "number") {
    input = document.createElement("input");
    input.type = "number";
    input.step = "any";
    input.value = String(value);
    input.placeholder = String(value);
  } else if (schema.enum) {
    input = document.createElement("select");
    for (const option of schema.enum) {
      input.append(new Option(option, option, false, option === value));
    }
  } else {
    input = document.createElement("input");
    input.type = typeof value === "boolean" ? "checkbox" : "text";
    if (typeof value === "boolean") input.checked = value;
    else input.value = value ?? "";
  }
  input.name = path;
  input.id = `field-${path.replaceAll(/[._]/g, "-")}`;
  input.dataset.kind = typeof value;
  label.append(name, unit, input);
  return label;
}

const GROUPS = ["wheel", "rail", "contact", "creep", "operation", "acoustics"];
const NESTED = new Set(["vertical", "lateral", "modes"]);

/** The case's other fields the schema knows, so they can be given in the JSON box. */
function listOtherFields(caseBody) {
  const list = $("other-fields-list");
  list.replaceChildren();
  for (const group of GROUPS) {
    const props = objectForm(fieldSchema(group))?.properties ?? {};
    for (const key of Object.keys(props)) {
      // The rail's other form and the wheel's modes are whole objects, not single fields.
      if (caseBody[group]?.[key] !== undefined || NESTED.has(key)) continue;
      const schema = fieldSchema(`${group}.${key}`) ?? {};
      const li = document.createElement("li");
      const code = document.createElement("code");
      code.textContent = `${group}.${key}`;
      li.append(code, schema.unit ? ` [${schema.unit}]` : "");
      li.title = schema.description ?? "";
      list.append(li);
    }
  }
  $("other-fields").hidden = !list.childElementCount;
}

/** Set a dotted field in a nested object, making the objects on its way. */
function setPath(target, path, value) {
  const keys = path.split(".");
  let node = target;
  for (const key of keys.slice(0, -1)) node = node[key] ??= {};
  node[keys.at(-1)] = value;
}

const isObject = (v) => v !== null && typeof v === "object" && !Array.isArray(v);

/** Objects merged key by key (the JSON box over the form), arrays and scalars replaced. */
function merge(base, over) {
  const out = { ...base };
  for (const [key, value] of Object.entries(over)) {
    out[key] = isObject(value) && isObject(out[key]) ? merge(out[key], value) : value;
  }
  return out;
}

/** The case the form describes, or a Problem naming the field it cannot read. */
function readCase() {
  const body = { preset: preset.name };
  const errors = [];
  for (const input of document.querySelectorAll("#case-fields [name]")) {
    if (input.dataset.kind === "number") {
      // An emptied field is left out: the preset's value applies.
      if (input.validity.badInput) errors.push({ field: input.name, message: "not a number" });
      else if (input.value.trim() !== "") setPath(body, input.name, Number(input.value));
    } else if (input.type === "checkbox") {
      setPath(body, input.name, input.checked);
    } else if (input.value !== "") {
      setPath(body, input.name, input.value);
    }
  }
  const text = $("case-extra").value.trim();
  let extra = null;
  if (text) {
    try {
      extra = JSON.parse(text);
      if (!isObject(extra)) throw new Error("give a JSON object");
    } catch (error) {
      errors.push({ field: "extra", message: `More fields: ${error.message}` });
    }
  }
  if (errors.length) return { errors };
  return { body: extra ? merge(body, extra) : body };
}

/** The problem of a form the page cannot turn into a case. */
function formProblem(errors) {
  const detail = "The form has values that cannot be sent.";
  return new Problem({ title: "Invalid input", detail, errors });
}

// ---------------------------------------------------------------- results

/** A number to ``digits`` significant digits (trailing zeros kept: 121.0 dB), or as text. */
function fmt(value, digits = 4) {
  if (value === null || value === undefined) return "–";
  if (typeof value !== "number") return String(value);
  const options = { minimumSignificantDigits: digits, maximumSignificantDigits: digits };
  return new Intl.NumberFormat("en", { ...options, useGrouping: false }).format(value);
}

/** Put a value in an element; its full number stays in data-value for tests and copies. */
function put(id, value, digits) {
  const el = $(id);
  el.textContent = fmt(value, digits);
  el.dataset.value = value ?? "";
}

function showPrediction(p) {
  put("prediction-squeal", p ? (p.squeal ? "yes" : "no") : null);
  $("prediction-squeal").className = p ? (p.squeal ? "yes" : "no") : "";
  put("prediction-spl", p?.spl, 4);
  put("prediction-frequency", p?.frequency, 5);
  put("prediction-velocity", p?.velocity_amplitude, 4);
  put("prediction-growth", p?.growth_rate, 4);
  put("prediction-regime", p?.regime);
  put("prediction-damping", p?.modal_damping, 4);
  const list = $("prediction-warnings");
  list.replaceChildren();
  for (const warning of p?.scope?.warnings ?? []) {
    const li = document.createElement("li");
    const code = document.createElement("code");
    code.textContent = warning.code;
    li.append(code, ` ${warning.message}`);
    list.append(li);
  }
}

function showStability(s) {
  put("stability-regime", s?.regime);
  const body = $("stability-modes").tBodies[0];
  body.replaceChildren();
  for (const mode of s?.modes ?? []) {
    const row = body.insertRow();
    row.id = `stability-mode-${mode.index}`;
    row.insertCell().textContent = String(mode.index);
    const cells = [[mode.frequency, 5], [mode.growth_rate, 4], [mode.modal_damping, 4]];
    for (const [value, digits] of cells) row.insertCell().textContent = fmt(value, digits);
  }
}

/** Show an SVG blob in an <img>, releasing the image it replaces. */
function showPlot(id, blob) {
  const img = $(id);
  if (img.src.startsWith("blob:")) URL.revokeObjectURL(img.src);
  if (!blob) {
    img.removeAttribute("src");
    img.hidden = true;
    return;
  }
  img.src = URL.createObjectURL(blob);
  img.hidden = false;
}

// ---------------------------------------------------------------- on every change

let pending = null; // the AbortController of the latest round of requests

/** Ask for the prediction, the stability modes and the sweep of the case as it now is. */
async function refresh() {
  pending?.abort(); // a newer edit: the older answers would only flicker past
  pending = new AbortController();
  const { signal } = pending;
  clearInvalid();
  const read = readCase();
  if (read.errors) {
    $("busy").hidden = true; // the aborted round never ends its own marker
    showProblem("case-problem", formProblem(read.errors));
    return;
  }
  showProblem("case-problem", null);
  $("busy").hidden = false;
  const body = read.body;
  const tasks = [
    api("/predict", { method: "POST", body, signal }).then(showPrediction),
    api("/stability", { method: "POST", body, signal }).then(
      (stability) => {
        showStability(stability);
        showProblem("stability-problem", null);
      },
      (error) => {
        if (aborted(error)) return;
        showStability(null);
        showProblem("stability-problem", error);
      },
    ),
    refreshSweep(body, signal),
  ];
  const [prediction] = await Promise.allSettled(tasks);
  if (signal.aborted) return;
  $("busy").hidden = true;
  if (prediction.status === "rejected") {
    showPrediction(null);
    // A refused case is about the form: its problem goes beside it, once, not in every box.
    showProblem("case-problem", prediction.reason);
    if (prediction.reason?.doc?.status === 422) {
      showProblem("stability-problem", null);
      showProblem("sweep-problem", null);
    }
  }
}

async function refreshSweep(caseBody, signal) {
  const start = Number($("sweep-start").value);
  const stop = Number($("sweep-stop").value);
  const field = $("sweep-field").value || "contact.angle";
  const axes = [{ field, start, stop, num: SWEEP_POINTS, scale: "linear" }];
  try {
    const body = { case: caseBody, axes };
    showPlot("sweep-plot", await api("/sweep", { method: "POST", body, accept: SVG, signal }));
    showProblem("sweep-problem", null);
  } catch (error) {
    if (aborted(error)) return;
    showPlot("sweep-plot", null);
    showProblem("sweep-problem", error);
  }
}

/** The numeric fields of the form as the sweep's choices (the angle chosen at first). */
function fillSweepFields() {
  const select = $("sweep-field");
  const chosen = select.value || "contact.angle";
  select.replaceChildren();
  for (const input of document.querySelectorAll('#case-fields input[type="number"]')) {
    select.append(new Option(input.name, input.name, false, input.name === chosen));
  }
}

/** A new swept field: a range around its value (the angle: 0 to 0.3 rad). */
function sweepFieldChanged() {
  const field = $("sweep-field").value;
  const input = document.querySelector(`#case-fields [name="${CSS.escape(field)}"]`);
  const value = Number(input?.value);
  let [start, stop] = value ? [value / 2, value * 1.5] : [0, 1];
  if (field === "contact.angle") [start, stop] = [0, 0.3];
  $("sweep-start").value = String(Number(start.toPrecision(6)));
  $("sweep-stop").value = String(Number(stop.toPrecision(6)));
  schedule();
}

let timer = 0;
function schedule() {
  clearTimeout(timer);
  timer = setTimeout(refresh, DEBOUNCE_MS);
}

// ---------------------------------------------------------------- simulation

let job = null; // {id, controller}
let submitting = null; // the AbortController of the latest submission

async function simulate() {
  const read = readCase();
  if (read.errors) {
    showProblem("simulation-problem", formProblem(read.errors));
    return;
  }
  job?.controller.abort();
  const controller = new AbortController();
  submitting = controller; // the latest submission, whether or not it made a job
  const duration = Number($("simulation-duration").value);
  const body = { ...read.body, simulation: { duration } };
  showProblem("simulation-problem", null);
  showPlot("simulation-plot", null);
  $("simulation-result").hidden = true;
  setProgress(0, "submitting");
  $("simulate-button").disabled = true;
  try {
    let state = await api("/simulate", { method: "POST", body, signal: controller.signal });
    job = { id: state.id, controller };
    $("simulate-cancel").hidden = false;
    // Polled less often as it runs on (up to every 2 s), and watched for WATCH_MS at most:
    // a job with no live worker stays queued, and the page must not poll it for ever.
    const until = Date.now() + WATCH_MS;
    for (let k = 0; !FINISHED.has(state.status); k++) {
      setProgress(state.progress, state.status);
      if (Date.now() > until) {
        throw new Error(`job ${state.id} still ${state.status} after ${WATCH_MS / 60000} min: ` +
          "stopped watching it (GET /simulate/{id} tells how it ends)");
      }
      const wait = Math.min(2000, POLL_MS * 1.15 ** k);
      await new Promise((resolve) => setTimeout(resolve, wait));
      state = await api(`/simulate/${state.id}?history=false`, { signal: controller.signal });
    }
    setProgress(state.progress, state.status);
    if (state.status === "succeeded") {
      showSimulationResult(state.result);
      const { signal } = controller;
      showPlot("simulation-plot", await api(`/simulate/${state.id}/plot`, { accept: SVG, signal }));
    } else if (state.error) {
      showProblem("simulation-problem", new Problem(state.error));
    }
  } catch (error) {
    if (!aborted(error)) {
      if (!job || job.controller !== controller) setProgress(null, ""); // no job was made
      showProblem("simulation-problem", error);
    }
  } finally {
    if (submitting === controller) { // a newer submission ends its own
      $("simulate-button").disabled = false;
      $("simulate-cancel").hidden = true;
    }
  }
}

async function cancelSimulation() {
  if (!job) return;
  try {
    await api(`/simulate/${job.id}`, { method: "DELETE" });
  } catch (error) {
    showProblem("simulation-problem", error);
  }
}

function setProgress(fraction, status) {
  const bar = $("simulation-progress");
  bar.hidden = fraction === null;
  if (fraction !== null) bar.value = fraction;
  bar.dataset.status = status;
  const percent = fraction === null ? "" : ` ${Math.round(100 * fraction)} %`;
  $("simulation-status").textContent = `${status}${percent}`;
}

function showSimulationResult(result) {
  const list = $("simulation-result");
  list.replaceChildren();
  const rows = [
    ["SPL [dB]", "spl"], ["Frequency [Hz]", "frequency"],
    ["Velocity amplitude [m/s]", "velocity_amplitude"], ["Growth rate [1/s]", "growth_rate"],
    ["Settled", "settled"], ["Wall time [s]", "wall_time"],
  ];
  for (const [label, key] of rows) {
    const dt = document.createElement("dt");
    dt.textContent = label;
    const dd = document.createElement("dd");
    dd.id = `simulation-${key.replaceAll("_", "-")}`;
    dd.textContent = fmt(result?.[key]);
    list.append(dt, dd);
  }
  list.hidden = false;
}

// ---------------------------------------------------------------- start

async function loadPreset(name) {
  try {
    preset = await api(`/presets/${encodeURIComponent(name)}`);
  } catch (error) {
    showProblem("case-problem", error);
    return;
  }
  $("preset-description").textContent = preset.description;
  buildForm(preset.case);
  await refresh();
}

async function start() {
  const key = $("api-key");
  key.value = sessionStorage.getItem("squeal-api-key") ?? "";
  key.addEventListener("change", () => {
    sessionStorage.setItem("squeal-api-key", key.value.trim());
    main();
  });
  $("case-form").addEventListener("input", schedule);
  $("case-form").addEventListener("submit", (event) => event.preventDefault());
  $("sweep-start").addEventListener("input", schedule);
  $("sweep-stop").addEventListener("input", schedule);
  $("sweep-field").addEventListener("change", sweepFieldChanged);
  $("preset").addEventListener("change", (event) => loadPreset(event.target.value));
  $("simulate-button").addEventListener("click", simulate);
  $("simulate-cancel").addEventListener("click", cancelSimulation);
  await main();
}

/** The schema's units and the presets; then the first preset. */
async function main() {
  try {
    schemas = (await api("/openapi.json")).components?.schemas ?? {};
  } catch {
    schemas = {}; // units are a nicety: the form works with the field paths alone
  }
  try {
    const { presets } = await api("/presets");
    const select = $("preset");
    const chosen = select.value;
    select.replaceChildren(
      ...presets.map((p) => new Option(p.name, p.name, false, p.name === chosen)),
    );
    await loadPreset(select.value);
  } catch (error) {
    if (error?.doc?.status === 401) $("api-key-box").open = true;
    showProblem("case-problem", error);
  }
}

start();
