// Record: the queue says what to demonstrate next (highest normalised entropy, leased to this
// station), the hand shows its start and goal, the operator clicks the grasps the subject
// goes through and submits; the next query follows.

import { api, ApiError, storedToken } from "./api.js";
import { loadCatalog, objectOptions, thumbnailUrl } from "./catalog.js";
import { GloveProposal } from "./glove.js";
import { GraspPalette } from "./palette.js";
import { busy, clearErrors, el, format, graspLabel, initPage, showError } from "./ui.js";
import { HandView, sequencePosition } from "./viewer.js";

const form = document.querySelector("#record-form");
const objectChoice = document.querySelector("#object-choice");
const queryBox = document.querySelector("#query");
const sequenceList = document.querySelector("#sequence");
const sequenceNote = document.querySelector("#sequence-note");
const result = document.querySelector("#result");
const submit = document.querySelector("#submit");

const state = {
  catalog: null,
  query: null, // {object, start, goal, normalized_entropy, demonstrations, ...}
  claimed: false, // whether this station holds a lease on the query
  expires: null,
  sequence: [],
  idempotencyKey: null, // one per submission, kept for its retries
};

let hand;
let glove; // the proposal from a glove recording, if one was loaded

function objectName(id) {
  return state.catalog.object(id)?.name ?? id;
}

function currentObject() {
  return state.query?.object ?? (objectChoice.value || null);
}

/** Ask the queue for the next query: a lease when the token allows it, else the ranking. */
async function nextQuery({ skip = false } = {}) {
  const previous = state.claimed ? state.query : null;
  const object = objectChoice.value || null;
  let query = null;
  let claimed = false;
  let expires = null;
  clearErrors(form);
  if (storedToken()) {
    try {
      const claim = await api.post("/queries/claim", { object });
      ({ query } = claim);
      claimed = true;
      expires = claim.expires_at;
    } catch (error) {
      if (!(error instanceof ApiError) || ![401, 403].includes(error.status)) throw error;
    }
  }
  if (!query) {
    const ranked = await api.get("/queries", { object, limit: skip && state.query ? 50 : 1 });
    const index = skip && state.query ? ranked.findIndex((q) => same(q, state.query)) + 1 : 0;
    query = ranked[index % Math.max(ranked.length, 1)] ?? null;
  }
  if (previous && !same(previous, query)) await release(previous);
  Object.assign(state, { query, claimed, expires });
  state.sequence = query ? [query.start] : [];
  state.idempotencyKey = null;
  glove.forget();
  renderQuery();
  renderSequence();
  // Start, goal and back once: the hand ends where the subject begins.
  if (query) hand.play([query.start, query.goal, query.start], query.object);
}

function same(a, b) {
  return a && b && a.object === b.object && a.start === b.start && a.goal === b.goal;
}

function release(query, keepalive = false) {
  return api.delete(`/queries/claims/${query.object}/${query.start}/${query.goal}`, { keepalive })
    .catch(() => null); // expired already: nothing to give back
}

function graspFigure(id, role, object) {
  const grasp = state.catalog.grasp(id);
  return el("figure", { class: `grasp-figure ${role}` },
    el("img", { src: thumbnailUrl(id, object), alt: "", width: 120, height: 120 }),
    el("figcaption", {}, el("span", { class: "role" }, role), el("strong", {}, graspLabel(grasp)),
      el("span", { class: "muted" }, `${grasp.category} · ${grasp.opposition}`)));
}

function renderQuery() {
  const query = state.query;
  if (!query) {
    queryBox.replaceChildren(el("p", {}, "Nothing to record: every parent set is decided."));
    return;
  }
  const entropy = query.normalized_entropy;
  queryBox.replaceChildren(
    el("div", { class: "query-grasps" },
      graspFigure(query.start, "start", query.object),
      el("span", { class: "arrow", "aria-hidden": "true" }, "→"),
      graspFigure(query.goal, "goal", query.object)),
    el("dl", { class: "query-facts" },
      el("dt", {}, "Object"), el("dd", { id: "query-object" }, objectName(query.object)),
      el("dt", {}, "Demonstrations"),
      el("dd", { id: "query-demonstrations" }, String(query.demonstrations)),
      el("dt", { title: "normalised entropy of the policy at this start and goal (eq. 19)" },
        "Entropy H′"),
      el("dd", { title: `over the ${query.actions} moves the policy allows here` },
        el("meter", { min: 0, max: 1, value: entropy, "aria-label": "H′" }),
        ` ${format.entropy(entropy)}`),
      el("dt", {}, "Queue"),
      el("dd", {}, state.claimed ? `yours until ${format.clock(state.expires)}`
        : "not leased (needs an operator token)")),
    el("div", { class: "actions" },
      el("button", { type: "button", onclick: () => hand.show(query.start, query.object) },
        "Show start"),
      el("button", { type: "button", onclick: () => hand.show(query.goal, query.object) },
        "Show goal"),
      el("button", { type: "button",
        onclick: () => hand.play([query.start, query.goal, query.start], query.object) },
      "Start ⇄ goal")));
  queryBox.dataset.start = query.start;
  queryBox.dataset.goal = query.goal;
  queryBox.dataset.object = query.object;
}

function renderSequence() {
  const { sequence, query } = state;
  sequenceList.replaceChildren(...sequence.map((id, index) => {
    const grasp = state.catalog.grasp(id);
    const marks = [];
    if (index === 0 && query && id === query.start) marks.push("start");
    if (index === sequence.length - 1 && query && id === query.goal && index > 0) marks.push("goal");
    const chip = el("li", { class: `chip ${marks.join(" ")}`, dataset: { grasp: id } },
      el("img", { src: thumbnailUrl(id), alt: "", width: 32, height: 32 }),
      el("span", {}, graspLabel(grasp)),
      marks.length ? el("span", { class: "mark" }, marks.join(", ")) : null);
    glove.decorate(chip, index, id);
    return chip;
  }));
  if (!sequence.length) sequenceList.append(el("li", { class: "empty" }, "No grasp yet."));
  sequenceNote.textContent = sequenceAdvice();
  document.querySelector("#undo").disabled = !sequence.length;
  document.querySelector("#clear").disabled = !sequence.length;
  document.querySelector("#play-sequence").disabled = sequence.length < 2;
}

function sequenceAdvice() {
  const { sequence, query } = state;
  if (!query) return "";
  if (!sequence.length) return `Begin with the start grasp ${query.start}.`;
  const last = sequence[sequence.length - 1];
  if (sequence[0] !== query.start) {
    return `This sequence starts at ${sequence[0]}, not at the query's ${query.start}: it will be `
      + "stored, and teach the parent sets it passes through.";
  }
  if (sequence.length === 1) return `Add the grasps the subject goes through, up to the goal ${query.goal}.`;
  if (last !== query.goal) return `The last grasp is taken as the goal; the query's goal is ${query.goal}.`;
  return "Ready to record.";
}

function addGrasp(grasp) {
  if (state.sequence[state.sequence.length - 1] !== grasp.id) {
    state.sequence.push(grasp.id); // a repeat is a hold: it collapses
    state.idempotencyKey = null;
  }
  renderSequence();
  hand.show(grasp.id, currentObject());
}

function undo() {
  state.sequence.pop();
  glove.truncate(state.sequence.length);
  state.idempotencyKey = null;
  renderSequence();
  const last = state.sequence[state.sequence.length - 1];
  if (last) hand.show(last, currentObject());
}

function describe(keys) {
  return keys.map((k) => `${k.state} → ${k.action} (goal ${k.goal})`).join(", ");
}

async function record(event) {
  event.preventDefault();
  clearErrors(form);
  const subject = form.subject.value.trim();
  if (!subject) {
    showError(form, new ApiError(422, [{ loc: ["body", "subject"], msg: "enter the subject's id" }]));
    return;
  }
  state.idempotencyKey ??= crypto.getRandomValues(new Uint32Array(4)).join("-");
  const sent = { object: currentObject(), sequence: [...state.sequence], subject,
    notes: form.notes.value, stream_id: glove.streamId ?? undefined };
  await busy(submit, async () => {
    try {
      const recorded = await api.post("/demonstrations", sent,
        { headers: { "Idempotency-Key": state.idempotencyKey } });
      state.claimed = false; // the lease ends with the submission
      showResult(recorded, sent);
      form.notes.value = "";
      await nextQuery();
      document.querySelector("#grasp-search").focus();
    } catch (error) {
      showError(form, error);
    }
  });
}

function showResult(recorded, sent) {
  const items = [
    el("p", { class: "ok" }, el("strong", {}, `Recorded demonstration #${recorded.id}`),
      ` — ${objectName(sent.object)}, ${sent.sequence.join(" → ")}, subject ${sent.subject}.`),
    el("p", {}, `Parent sets updated: ${describe(recorded.updated)}.`),
  ];
  if (recorded.novel.length) {
    items.push(el("p", { class: "novel" }, "Novel transitions (the expert model called them "
      + `impossible; learning takes them in): ${describe(recorded.novel)}.`));
  }
  result.replaceChildren(...items);
  result.dataset.id = recorded.id;
}

async function main() {
  initPage();
  hand = new HandView(document.querySelector("#hand"), {
    caption: (status) => {
      const { kind, grasps, object } = status.command;
      const held = object ? ` holding the ${objectName(object).toLowerCase()}` : "";
      if (kind === "grasp") return `Grasp ${graspLabel(state.catalog.grasp(grasps[0]))}${held}.`;
      if (kind === "sequence") return `${grasps.join(" → ")}${held}: ${sequencePosition(status)}.`;
      return "";
    },
  });
  state.catalog = await loadCatalog();
  glove = new GloveProposal(document.querySelector("#glove-file"),
    document.querySelector("#glove-status"), {
      catalog: state.catalog,
      context: () => ({ object: currentObject(), subject: form.subject.value.trim() }),
      onPropose: (sequence) => {
        state.sequence = [...sequence];
        state.idempotencyKey = null;
        renderSequence();
        hand.play(sequence, currentObject());
      },
      onSwap: (index, grasp) => {
        state.sequence[index] = grasp;
        state.idempotencyKey = null;
        renderSequence();
        hand.show(grasp, currentObject());
      },
    });
  objectOptions(objectChoice, state.catalog.objects, { value: "", label: "Any (the queue chooses)" });
  const palette = new GraspPalette(document.querySelector("#palette"), state.catalog.grasps,
    { onPick: addGrasp });
  const markObject = () => palette.markInfeasible(
    state.catalog.object(currentObject())?.infeasible_grasps ?? []);
  await hand.start();
  const advance = (options) => nextQuery(options).then(markObject)
    .catch((error) => showError(form, error));
  objectChoice.addEventListener("change", () => advance());
  document.querySelector("#skip-query").addEventListener("click", (event) =>
    busy(event.currentTarget, () => advance({ skip: true })));
  document.querySelector("#undo").addEventListener("click", undo);
  document.querySelector("#clear").addEventListener("click", () => {
    state.sequence = [];
    state.idempotencyKey = null;
    glove.forget();
    renderSequence();
  });
  document.querySelector("#play-sequence").addEventListener("click", () =>
    hand.play(state.sequence, currentObject()));
  form.addEventListener("submit", record);
  document.querySelector("#grasp-search").addEventListener("keydown", (event) => {
    if (event.key === "Enter" && (event.ctrlKey || event.metaKey)) form.requestSubmit(submit);
  });
  addEventListener("pagehide", () => {
    if (state.claimed && state.query) release(state.query, true);
  });
  await advance();
}

main();
