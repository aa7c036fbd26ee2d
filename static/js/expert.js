// Expert: the paper's III-A.1 step for one object. The 33 x 33 matrix of transition classes
// (letter and colour), each cell with the movements of the direct transition and the rule that
// decided its class; an admin overrides a cell with a reason after seeing which parent sets of
// the learned policy and which generated plans it changes, and can undo an override the same
// way. Every change is listed with who made it and why.

import { api, ApiError } from "./api.js";
import { loadCatalog, objectOptions } from "./catalog.js";
import {
  busy, clearErrors, clearFieldError, el, format, graspLabel, initPage, sequenceSteps, showError,
} from "./ui.js";

const ADMIN_REASON = "Changing the expert's transition classes needs an admin token of the lab.";
const LETTER = { easy: "E", complex: "C", impossible: "×" };
const OVERRIDES = new Set(["override", "object_override"]);

const form = document.querySelector("#expert-form");
const overrideForm = document.querySelector("#override-form");
const impactBox = document.querySelector("#impact");
const applyButton = document.querySelector("#apply-override");
const undoButton = document.querySelector("#undo-override");
let catalog;
let matrix = null; // GET /transitions/matrix of the chosen object
let inferred = null; // GET /transitions/inferred of the chosen object: p from demonstrations
let selected = null; // {from, to}
let pending = null; // {kind: "set" | "undo", class}: what the impact shown would store
let focusCell = { row: 0, column: 1 };

const name = (id) => catalog.grasp(id)?.name ?? String(id);
const objectName = () => catalog.object(matrix.object)?.name.toLowerCase() ?? matrix.object;

function cellOf(from, to) {
  const i = matrix.grasps.indexOf(from);
  const j = matrix.grasps.indexOf(to);
  return { cls: matrix.classes[i][j], rule: matrix.rules[i][j],
    movements: matrix.movements[i][j], changes: matrix.changes[i][j],
    between: matrix.intermediates[i][j],
    override: matrix.overrides.find((o) => o.from === from && o.to === to
      && (o.scope === matrix.object || (o.scope === "*" && matrix.rules[i][j] === "override"))) };
}

function renderMatrix() {
  const ids = matrix.grasps;
  const head = el("tr", {}, el("th", { scope: "col", class: "corner" },
    el("span", { class: "visually-hidden" }, "from \\ to")),
  ids.map((id) => el("th", { scope: "col", title: `to ${graspLabel(catalog.grasp(id))}` },
    String(id))));
  const rows = ids.map((from, i) => el("tr", {},
    el("th", { scope: "row", title: `from ${graspLabel(catalog.grasp(from))}` }, String(from)),
    ids.map((to, j) => {
      const cls = matrix.classes[i][j];
      if (!cls) return el("td", { class: "hold", "aria-hidden": "true" }, "");
      const rule = matrix.rules[i][j];
      const overridden = OVERRIDES.has(rule);
      const disagrees = inferred.disagrees[i][j];
      return el("td", {}, el("button", {
        type: "button", tabindex: "-1",
        class: `cell ${cls}${overridden ? " overridden" : ""}${disagrees ? " disagrees" : ""}`,
        dataset: { from, to, row: i, column: j, cls, rule },
        "aria-label": `${from} ${name(from)} to ${to} ${name(to)}: ${cls}`
          + `${overridden ? ", overridden" : ""}${disagrees ? ", demonstrations disagree" : ""}`,
        title: `${from} → ${to}: ${cls} (${rule}); ${inferredText(i, j)}`,
      }, LETTER[cls]));
    })));
  const table = el("table", { class: "class-matrix", id: "class-matrix" },
    el("thead", {}, head), el("tbody", {}, rows));
  document.querySelector("#matrix").replaceChildren(table);
  const counts = { easy: 0, complex: 0, impossible: 0 };
  for (const row of matrix.classes) for (const cls of row) if (cls) counts[cls] += 1;
  const overridden = matrix.rules.flat().filter((rule) => OVERRIDES.has(rule)).length;
  const disagreeing = inferred.disagrees.flat().filter(Boolean).length;
  document.querySelector("#matrix-summary").textContent = `${counts.easy} easy, `
    + `${counts.complex} complex, ${counts.impossible} impossible transitions for the `
    + `${objectName()}; ${overridden} decided by an override; the demonstrations disagree `
    + `with ${disagreeing}.`;
  table.addEventListener("click", (event) => {
    const button = event.target.closest("button.cell");
    if (!button) return;
    select(Number(button.dataset.from), Number(button.dataset.to), { focus: false });
    revealCellCard();
  });
  table.addEventListener("keydown", moveFocus);
  rovingFocus(focusCell.row, focusCell.column, false);
}

/** One Tab stop for the matrix: the arrow keys move between cells (holds are skipped). */
function rovingFocus(row, column, focus = true) {
  const n = matrix.grasps.length;
  row = Math.max(0, Math.min(n - 1, row));
  column = Math.max(0, Math.min(n - 1, column));
  if (row === column) column += column + 1 < n ? 1 : -1;
  const table = document.querySelector("#class-matrix");
  for (const button of table.querySelectorAll('button.cell[tabindex="0"]')) {
    button.tabIndex = -1;
  }
  const button = table.querySelector(`button.cell[data-row="${row}"][data-column="${column}"]`);
  button.tabIndex = 0;
  focusCell = { row, column };
  if (focus) button.focus();
}

function moveFocus(event) {
  const steps = { ArrowUp: [-1, 0], ArrowDown: [1, 0], ArrowLeft: [0, -1], ArrowRight: [0, 1] };
  const step = steps[event.key];
  if (!step) return;
  event.preventDefault();
  const from = event.target.closest("button.cell")?.dataset;
  let row = from ? Number(from.row) : focusCell.row;
  let column = from ? Number(from.column) : focusCell.column;
  row += step[0];
  column += step[1];
  if (row === column) { row += step[0]; column += step[1]; } // over the hold on the diagonal
  rovingFocus(row, column);
}

/** The p inferred from the demonstrations of a cell with its 95 % interval (q ~ Q*(p)). */
function inferredText(i, j) {
  if (!inferred.inferred[i][j]) return "inferred p 0 (impossible, never demonstrated)";
  const p = (x) => x.toFixed(2);
  return `inferred p ${p(inferred.p[i][j])} (95 % ${p(inferred.p_low[i][j])}–`
    + `${p(inferred.p_high[i][j])})`;
}

function describeRule(rule) {
  return el("span", {}, el("code", {}, rule), " — ", matrix.rule_help[rule] ?? "");
}

/** Scroll the clicked cell's explanation into view when it lies below the fold (the card
 * stacks under the matrix on narrow screens): else the click looks like it did nothing. */
function revealCellCard() {
  const card = document.querySelector(".cell-card");
  if (card.getBoundingClientRect().top < innerHeight - 120) return;
  const still = matchMedia("(prefers-reduced-motion: reduce)").matches;
  card.scrollIntoView({ block: "start", behavior: still ? "auto" : "smooth" });
}

/** Show one cell: class, deciding rule, movements, the grasps it must pass through, its
 * override if any. */
function select(from, to, { focus = true } = {}) {
  selected = { from, to };
  pending = null;
  const cell = cellOf(from, to);
  const i = matrix.grasps.indexOf(from);
  const j = matrix.grasps.indexOf(to);
  for (const button of document.querySelectorAll("button.cell.selected")) {
    button.classList.remove("selected");
    button.removeAttribute("aria-pressed");
  }
  const button = document.querySelector(`button.cell[data-from="${from}"][data-to="${to}"]`);
  button.classList.add("selected");
  button.setAttribute("aria-pressed", "true");
  rovingFocus(i, j, focus);
  history.replaceState(null, "", `?${new URLSearchParams({ object: matrix.object, from, to })}`
    + location.hash);
  document.querySelector("#cell-title").textContent = `${graspLabel(catalog.grasp(from))} → `
    + `${graspLabel(catalog.grasp(to))}, ${objectName()}`;
  const facts = [
    el("dt", {}, "Class"),
    el("dd", { id: "cell-class" }, el("span", { class: `cell-mark ${cell.cls}` }, LETTER[cell.cls]),
      ` ${cell.cls}`),
    el("dt", {}, "Decided by"), el("dd", { id: "cell-rule" }, describeRule(cell.rule)),
    el("dt", {}, "Movements"),
    el("dd", { id: "cell-movements" }, cell.movements.length
      ? cell.movements.map((m, k) => (cell.changes[k] ? `${m} (${cell.changes[k]})` : m))
        .join(" + ")
      : el("span", { class: "muted" }, "none listed")),
    el("dt", {}, "Inferred p"),
    el("dd", { id: "cell-inferred" }, `${inferredText(i, j).replace("inferred p ", "")} from `
      + `${inferred.demonstrations} demonstrated transitions of the ${objectName()}; the `
      + `class gives ${inferred.p_expert[i][j]}`, inferred.disagrees[i][j]
      ? el("strong", { class: "problem" }, ": the demonstrations disagree with the class") : ""),
    el("dt", {}, "Passes through"),
    el("dd", { id: "cell-between" }, cell.between.length
      ? cell.between.map((id) => graspLabel(catalog.grasp(id))).join(" or ")
      : el("span", { class: "muted" }, "no listed grasp in every order")),
  ];
  if (cell.override) {
    const o = cell.override;
    facts.push(el("dt", {}, "Override"), el("dd", { id: "cell-override" },
      `${o.class}${o.scope === "*" ? " for every object" : ""}: `, el("q", {}, o.reason || "no reason given"),
      el("span", { class: "muted" }, ` — ${o.by || "the seed"}, ${format.time(o.created_at)}`)));
  }
  document.querySelector("#cell-facts").replaceChildren(el("dl", { class: "cell-facts" }, facts));
  overrideForm.hidden = false;
  clearErrors(overrideForm);
  overrideForm.reset();
  impactBox.replaceChildren();
  document.querySelector("#override-result").replaceChildren();
  applyButton.textContent = "Store override";
  applyButton.disabled = true;
  undoButton.hidden = cell.rule !== "object_override";
}

function moveText(id) {
  return id === null ? "no move" : `${id} ${name(id)}`;
}

/** The impact of the pending change: the cell's class and p, the parent sets and plans. */
function renderImpact(impact, heading) {
  const same = impact.parent_sets_changed === 0 && impact.plans_changed === 0;
  const items = [el("p", {}, el("strong", {}, heading), ` ${impact.class_before} → `
    + `${impact.class_after} (p ${impact.p_before} → ${impact.p_after}; decided by `
    + `${impact.rule_before} → ${impact.rule_after}).`)];
  if (impact.rule_after === "infeasible_grasp") {
    items.push(el("p", { class: "problem" }, "A grasp of this cell is impossible on the "
      + "object, which decides before any override: nothing would change."));
  }
  items.push(el("p", { id: "impact-counts" }, same ? "The learned policy and its plans stay "
    + "as they are." : `${impact.parent_sets_changed} parent set`
    + `${impact.parent_sets_changed === 1 ? "" : "s"} of the learned policy and `
    + `${impact.plans_changed} generated plan${impact.plans_changed === 1 ? "" : "s"} change.`));
  // Only rows whose most probable next grasp (or plan) differs: a row whose Now equals its
  // After is no change, however its q shifts.
  const moved = impact.policy_changes.filter((c) => c.action_before !== c.action_after);
  const shifted = impact.policy_changes.length - moved.length;
  if (moved.length) {
    items.push(el("table", { id: "impact-policy" }, el("caption", {}, "Policy (largest change "
      + "first): where the most probable next grasp changes"),
    el("thead", {}, el("tr", {}, ["In grasp → goal", "Now", "After", "Largest Δq"]
      .map((h) => el("th", {}, h)))),
    el("tbody", {}, moved.map((c) => el("tr", {},
      el("td", {}, `${c.state} → ${c.goal}`), el("td", {}, moveText(c.action_before)),
      el("td", {}, moveText(c.action_after)), el("td", { class: "number" }, c.shift.toFixed(3)))))));
  }
  if (shifted) {
    items.push(el("p", { class: "muted", id: "impact-shifted" }, `${shifted} more parent set`
      + `${shifted === 1 ? "" : "s"} shift their probabilities but keep their most probable `
      + "next grasp."));
  }
  const key = (p) => (p ? p.grasps.join("-") : "");
  const replanned = impact.plans.filter((p) => key(p.before) !== key(p.after));
  if (replanned.length) {
    const plan = (p) => (p ? sequenceSteps(p.grasps, catalog.grasp)
      : el("span", { class: "muted" }, "no plan"));
    items.push(el("table", { id: "impact-plans" }, el("caption", {}, "Plans the policy "
      + "generates (II-D) that change"),
    el("thead", {}, el("tr", {}, ["Start → goal", "Now", "After"].map((h) => el("th", {}, h)))),
    el("tbody", {}, replanned.map((p) => el("tr", {},
      el("td", {}, `${p.start} → ${p.goal}`), el("td", {}, plan(p.before)),
      el("td", {}, plan(p.after)))))));
  }
  impactBox.replaceChildren(...items);
  impactBox.dataset.plansChanged = impact.plans_changed;
}

async function preview(kind, cls) {
  const { from, to } = selected;
  pending = { kind, class: cls };
  applyButton.disabled = true;
  impactBox.replaceChildren(el("p", { class: "muted" }, "Working out what it changes…"));
  try {
    const impact = await api.get(`/transitions/${from}/${to}/impact`,
      { object: matrix.object, class: cls ?? undefined });
    if (pending?.kind !== kind || pending.class !== cls) return; // another choice meanwhile
    renderImpact(impact, kind === "undo" ? "Undoing the override:" : `Setting it to ${cls}:`);
    applyButton.textContent = kind === "undo" ? "Undo override now" : "Store override";
    applyButton.disabled = false;
  } catch (error) {
    showError(overrideForm, error);
  }
}

async function apply(event) {
  event.preventDefault();
  clearErrors(overrideForm);
  if (!pending) return;
  const { from, to } = selected;
  const reason = overrideForm.reason.value.trim();
  if (pending.kind === "set" && !reason) {
    showError(overrideForm, new ApiError(422, [{ loc: ["body", "reason"],
      msg: "Say why: the reason is kept with the override and in the audit." }]));
    return;
  }
  const done = pending;
  await busy(applyButton, async () => {
    try {
      if (done.kind === "set") {
        await api.put(`/transitions/${from}/${to}`, { class: done.class, object: matrix.object,
          reason }, { askReason: ADMIN_REASON });
      } else {
        await api.delete(`/transitions/${from}/${to}`, { query: { object: matrix.object, reason },
          askReason: ADMIN_REASON });
      }
    } catch (error) {
      showError(overrideForm, error);
      return;
    }
    await load({ keep: { from, to } });
    document.querySelector("#override-result").replaceChildren(el("span", { class: "ok" },
      done.kind === "set" ? `Stored: ${from} → ${to} is ${done.class} for the ${objectName()}; `
        + "the policy is rebuilt with it." : `Undone: the rules decide ${from} → ${to} again.`));
  });
}

async function loadHistory() {
  const events = await api.get("/transitions/events", { object: matrix.object, limit: 50 });
  const box = document.querySelector("#history");
  if (!events.length) {
    box.replaceChildren(el("p", { class: "muted" }, "No override of this object has been "
      + "changed here yet (the seed's own overrides show in the matrix)."));
    return;
  }
  box.replaceChildren(el("table", { id: "history-table" },
    el("thead", {}, el("tr", {}, ["When", "Who", "Cell", "Change", "Reason"]
      .map((h) => el("th", {}, h)))),
    el("tbody", {}, events.map((e) => el("tr", { dataset: { change: e.change } },
      el("td", {}, format.time(e.created_at)), el("td", {}, e.by || "—"),
      el("td", {}, el("button", { type: "button", class: "link-button",
        onclick: () => select(e.from, e.to) }, `${e.from} → ${e.to}`),
      e.scope === "*" ? " (every object)" : ""),
      el("td", {}, e.change === "undo" ? `undone (was ${e.class_before})`
        : `${e.class_before ?? "rule"} → ${e.class_after}`),
      el("td", {}, e.reason))))));
}

/** The review queue: moves subjects demonstrated that the classes give p = 0 (no plan takes
 * them); Review opens the cell, where the expert may give it a class with a reason. */
async function loadNovel() {
  const novel = await api.get("/transitions/novel", { object: matrix.object });
  const box = document.querySelector("#novel");
  if (!novel.length) {
    box.replaceChildren(el("p", { class: "muted" }, `No standing demonstration of the `
      + `${objectName()} makes a move its classes call impossible.`));
    return;
  }
  box.replaceChildren(el("table", { id: "novel-table" },
    el("thead", {}, el("tr", {}, ["Move", "Demonstrations", "Subjects", "Last seen", "Class now",
      "Inferred p", ""].map((h) => el("th", {}, h)))),
    el("tbody", {}, novel.map((n) => el("tr", {},
      el("td", {}, sequenceSteps([n.from, n.to], catalog.grasp)),
      el("td", { class: "number" }, String(n.demonstrations)),
      el("td", {}, n.subjects.join(", ")),
      el("td", {}, format.time(n.last_seen_at)),
      el("td", {}, `${n.class} (${n.rule})`),
      el("td", { class: "number" }, `${n.p_inferred.toFixed(2)} (${n.p_low.toFixed(2)}–`
        + `${n.p_high.toFixed(2)})`),
      el("td", {}, el("button", { type: "button", class: "link-button",
        onclick: () => select(n.from, n.to) }, "Review")))))));
}

/** Load the chosen object's matrix (keeping a cell selected) and its history. */
async function load({ keep = null } = {}) {
  clearErrors(form);
  try {
    [matrix, inferred] = await Promise.all([
      api.get("/transitions/matrix", { object: form.object.value }),
      api.get("/transitions/inferred", { object: form.object.value })]);
    renderMatrix();
    if (keep) select(keep.from, keep.to, { focus: false });
    else {
      selected = null;
      overrideForm.hidden = true;
      document.querySelector("#cell-title").textContent = "Choose a cell";
    }
    await Promise.all([loadHistory(), loadNovel()]);
    document.body.dataset.loaded = matrix.object;
  } catch (error) {
    showError(form, error);
  }
}

async function main() {
  initPage();
  const [loaded, settings] = await Promise.all([loadCatalog(), api.get("/settings")]);
  catalog = loaded;
  for (const [cls, key] of [["easy", "p_easy"], ["complex", "p_complex"],
    ["impossible", "p_impossible"]]) {
    document.querySelector(`[data-p="${cls}"]`).textContent = String(settings[key]);
  }
  objectOptions(form.object, catalog.objects);
  const given = new URLSearchParams(location.search);
  form.object.value = given.get("object") || "ball";
  form.object.addEventListener("change", () => load());
  form.addEventListener("submit", (event) => { event.preventDefault(); load(); });
  overrideForm.addEventListener("change", (event) => {
    if (event.target.name === "class") preview("set", event.target.value);
  });
  overrideForm.addEventListener("submit", apply);
  overrideForm.reason.addEventListener("input", () => clearFieldError(overrideForm, "reason"));
  undoButton.addEventListener("click", () => preview("undo", null));
  const from = Number(given.get("from"));
  const to = Number(given.get("to"));
  await load({ keep: from && to && from !== to ? { from, to } : null });
}

main();
