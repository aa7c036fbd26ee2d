// Record: the queue says what to demonstrate next (highest normalised entropy, leased to this
// station: record-lease.js), the hand shows its start and goal, the operator picks the grasps
// the subject goes through (record-sequence.js) and submits; the next query follows. A query
// can be skipped with a reason (record-skip.js), the last recording of the session undone
// (retracted), and the session's recordings per subject are counted against the lab's target.

import { api, ApiError, askForToken, storedToken, TOKEN_EVENT } from "./api.js";
import { loadCatalog, objectOptions, thumbnailUrl } from "./catalog.js";
import { GloveProposal } from "./glove.js";
import { bindShortcuts } from "./keys.js";
import { GraspPalette } from "./palette.js";
import { nextLease, RECORD_REASON, releaseQuery, sameQuery } from "./record-lease.js";
import { renderSequence as showSequence, revealMessage } from "./record-sequence.js";
import { bindSkipDialog } from "./record-skip.js";
import { sequenceProblem } from "./sequence-rules.js";
import {
  lastStanding, lastSubject, markRetracted, perSubject, rememberRecording, sessionRecordings,
} from "./session.js";
import {
  busy, chooseToken, clearErrors, clearFieldError, confirmed, el, format, graspLabel, initPage,
  showError, showPicture,
} from "./ui.js";
import { HandView, viewCaption } from "./viewer.js";

const form = document.querySelector("#record-form");
const objectChoice = document.querySelector("#object-choice");
const queryBox = document.querySelector("#query");
const sequenceNote = document.querySelector("#sequence-note");
const result = document.querySelector("#result");
const submit = document.querySelector("#submit");

const state = {
  catalog: null,
  horizon: null, // D: a demonstration has at most D + 1 grasps
  query: null, // {object, start, goal, normalized_entropy, demonstrations, ...}
  claimed: false, // whether this station holds a lease on the query
  expires: null,
  leaseProblem: null, // why the query is not leased, in the operator's words
  sequence: [],
  idempotencyKey: null, // one per submission, kept for its retries
  carried: null, // {subject, id}: the subject kept from an earlier recording, not confirmed yet
  target: null, // the lab's recordings per subject and session (GET /subjects)
};

let hand;
let palette;
let glove; // the proposal from a glove recording, if one was loaded

function objectName(id) {
  return state.catalog.object(id)?.name ?? id;
}

function currentObject() {
  return state.query?.object ?? (objectChoice.value || null);
}

/** Ask the queue for the next query: a lease when the token allows it, else the ranking.
 * `replay: false` keeps the hand where it is (the same query, leased now). */
async function nextQuery({ skip = false, replay = true } = {}) {
  const previous = state.claimed ? state.query : null;
  const object = objectChoice.value || null;
  clearErrors(form);
  // A change of object gives the held query back first, so that it is not held against this
  // very station (the queue would hand out the one after it); a skip keeps it until the next
  // one is leased, which is then another.
  if (previous && !skip) await releaseQuery(previous);
  const lease = await nextLease(object, { skipPast: skip ? state.query : null });
  const { query } = lease;
  if (previous && skip && !sameQuery(previous, query)) await releaseQuery(previous);
  const moved = !sameQuery(state.query, query);
  const previousQuery = state.query;
  Object.assign(state, lease, { leaseProblem: lease.claimed ? null : lease.leaseProblem });
  state.sequence = query ? [query.start] : [];
  state.idempotencyKey = null;
  glove.forget();
  renderQuery();
  renderSequence();
  renderCarried();
  // Start, goal and back once: the hand ends where the subject begins.
  if (query && (replay || moved)) {
    if (moved) hand.forgetShown(); // its caption names the previous query until the answer
    const playing = hand.play([query.start, query.goal, query.start], query.object);
    // A new query starts from the default camera: a view chosen for one is not carried over.
    if (moved && previousQuery) playing?.then(() => hand.look("reset"));
  }
}

/** Fill a query grasp's button: thumbnail (holding the object), name, category. */
function showFigure(button, id, object) {
  const grasp = state.catalog.grasp(id);
  showPicture(button.querySelector("img"), thumbnailUrl(id, object));
  button.querySelector("strong").textContent = graspLabel(grasp);
  button.querySelector(".muted").textContent = `${grasp.category} · ${grasp.opposition}`;
}

function leaseText() {
  if (state.claimed) return `yours until ${format.clock(state.expires)}`;
  return [`not leased: ${state.leaseProblem}`, storedToken() ? null : el("button", {
    type: "button", class: "link-button", onclick: chooseToken }, "Set token")];
}

function renderQuery() {
  const query = state.query;
  // The palette marks the grasps ruled out for the object of this query (it may have moved).
  palette.markInfeasible(ruledOut());
  document.querySelector("#query-grasps").hidden = !query;
  if (!query) {
    queryBox.replaceChildren(el("p", {}, "Nothing to record: every parent set is decided."));
    delete queryBox.dataset.start;
    return;
  }
  showFigure(document.querySelector("#show-start"), query.start, query.object);
  showFigure(document.querySelector("#show-goal"), query.goal, query.object);
  const entropy = query.normalized_entropy;
  queryBox.replaceChildren(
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
      el("dd", { id: "query-lease", dataset: { leased: String(state.claimed) } },
        el("span", { id: "query-strategy", class: "muted",
          title: "the lab's query_strategy setting, which the Progress advice uses too" },
        query.strategy), " · ", leaseText())));
  queryBox.dataset.start = query.start;
  queryBox.dataset.goal = query.goal;
  queryBox.dataset.object = query.object;
}

/** The grasps the expert ruled out for the object being recorded. */
function ruledOut() {
  return state.catalog.object(currentObject())?.infeasible_grasps ?? [];
}

function renderSequence() {
  showSequence(form, { sequence: state.sequence, query: state.query, horizon: state.horizon,
    catalog: state.catalog, ruledOut: ruledOut(), glove });
}

function sequenceChanged() {
  state.idempotencyKey = null;
  renderSequence();
}

function addGrasp(grasp) {
  if (state.sequence[state.sequence.length - 1] !== grasp.id) {
    state.sequence.push(grasp.id); // a repeat is a hold: it collapses
  }
  sequenceChanged();
  hand.show(grasp.id, currentObject());
}

function undo() {
  state.sequence.pop();
  glove.truncate(state.sequence.length);
  sequenceChanged();
  const last = state.sequence[state.sequence.length - 1];
  if (last) hand.show(last, currentObject());
}

function describe(keys) {
  return keys.map((k) => `${k.state} → ${k.action} (goal ${k.goal})`).join(", ");
}

/** What keeps the form from being recorded, as API-style field errors (none: []). */
function formProblems(subject) {
  const problems = [];
  if (!subject) problems.push({ loc: ["body", "subject"], msg: "enter the subject's id" });
  const sequence = state.sequence.length < 2
    ? "add the grasps the subject went through: a demonstration has at least 2 different grasps"
    : sequenceProblem(state.sequence, state.horizon);
  if (sequence) problems.push({ loc: ["body", "sequence"], msg: sequence });
  return problems;
}

async function record(event) {
  event.preventDefault();
  clearErrors(form);
  const subject = form.subject.value.trim();
  const problems = formProblems(subject);
  if (problems.length) {
    showError(form, new ApiError(422, problems));
    revealErrors();
    return;
  }
  if (!(await confirmOtherPair())) return;
  state.idempotencyKey ??= crypto.getRandomValues(new Uint32Array(4)).join("-");
  const sent = { object: currentObject(), sequence: [...state.sequence], subject,
    notes: form.notes.value, stream_id: glove.streamId ?? undefined };
  const focused = document.activeElement;
  await busy(submit, async () => {
    try {
      const recorded = await api.post("/demonstrations", sent, {
        headers: { "Idempotency-Key": state.idempotencyKey }, askReason: RECORD_REASON });
      // The submission ends the lease of the pair it recorded; a recording of another pair
      // gives the query back here, or it would stay held until its lease ran out.
      const leased = state.claimed ? state.query : null;
      state.claimed = false;
      if (leased && !sameQuery(leased, { ...recorded, object: sent.object })) {
        await releaseQuery(leased);
      }
      rememberRecording({ id: recorded.id, object: sent.object, sequence: sent.sequence,
        subject });
      showResult(recorded, sent);
      form.notes.value = "";
      state.carried = { subject, id: recorded.id }; // the next query may be another subject's
      renderSession();
      loadSubjects();
      await advance();
      // Ready for the next grasps, unless the operator went on to another field meanwhile
      // (typing the next subject): their keys must not land in the search.
      const now = document.activeElement;
      if (now === focused || now === submit || now === document.body) palette.search.focus();
    } catch (error) {
      showError(form, error);
      revealErrors();
    }
  });
}

/** Bring the form's first shown error into view above the Record bar; the sequence's error
 * replaces the note that said the same. */
function revealErrors() {
  if (!form.querySelector("[data-error-for='sequence']").hidden) sequenceNote.textContent = "";
  const shown = [...form.querySelectorAll(".field-error, .form-error")].find((e) => !e.hidden);
  if (shown) revealMessage(shown);
}

/** Whether to store the sequence: at once when it is the query's, through only grasps the
 * object allows; else the operator is asked (another pair, or a grasp ruled out). */
function confirmOtherPair() {
  const { sequence, query } = state;
  const first = sequence[0];
  const last = sequence[sequence.length - 1];
  const novel = sequence.filter((id) => ruledOut().includes(id));
  const otherPair = query && (first !== query.start || last !== query.goal);
  if (!otherPair && !novel.length) return Promise.resolve(true);
  const dialog = document.querySelector("#mismatch-dialog");
  const says = [];
  if (otherPair) {
    says.push(`This sequence goes ${first} → ${last}; the query is ${query.start} → `
      + `${query.goal}. It will be stored as a demonstration of ${first} → ${last} and teach `
      + "the parent sets it passes through; the query goes back to the queue.");
  }
  if (novel.length) {
    says.push(`${novel.map((id) => graspLabel(state.catalog.grasp(id))).join(", ")} `
      + `${novel.length === 1 ? "is" : "are"} ruled out for the ${objectName(currentObject())
        .toLowerCase()}: the transitions through ${novel.length === 1 ? "it" : "them"} are `
      + "recorded as novel.");
  }
  document.querySelector("#mismatch-title").textContent = otherPair
    ? "Record another pair than the query?" : "Record a grasp ruled out for this object?";
  document.querySelector("#mismatch-what").textContent = says.join(" ");
  return confirmed(dialog, "record", palette.search);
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
  revealMessage(result);
}

/** The warning beside Subject while it holds a subject carried over from a recording. */
function renderCarried() {
  const box = document.querySelector("#subject-carried");
  const { carried } = state;
  const shown = Boolean(carried && form.subject.value.trim() === carried.subject);
  box.hidden = !shown;
  form.subject.classList.toggle("carried", shown);
  if (!shown) return;
  const from = carried.id ? `from #${carried.id}` : "from the last recording";
  const text = box.querySelector(".text");
  text.textContent = "⚠ carried over";
  box.title = `Subject ${carried.subject} carried over ${from}: change it if another subject `
    + "does this one, or press Same subject.";
}

/** This session's recordings, per subject against the lab's target, and the undo button. */
function renderSession() {
  const counts = perSubject();
  const total = [...counts.values()].reduce((a, b) => a + b, 0);
  const retracted = sessionRecordings().filter((r) => r.retracted).length;
  const target = state.target;
  const summary = document.querySelector("#session-summary");
  const each = target ? ` (target ${target} each)` : ""; // hidden on narrow screens
  summary.textContent = total || retracted
    ? `Session: ${total} recorded${retracted ? `, ${retracted} undone` : ""}`
    : "Session: none yet";
  summary.append(el("span", { class: "target" }, each));
  const current = form.subject.value.trim();
  // The current subject first: on a narrow header the list is cut at its end.
  const ordered = [...counts].sort(([a], [b]) => (b === current) - (a === current));
  document.querySelector("#session-subjects").replaceChildren(...ordered.map(
    ([subject, count]) => el("li", { class: subject === current ? "current" : "",
      dataset: { subject, count } },
    el("span", { class: "who" }, subject),
    target ? el("meter", { min: 0, max: target, value: Math.min(count, target),
      "aria-label": `${subject}: ${count} of ${target}` }) : null,
    el("span", { class: "count" }, target ? `${count}/${target}` : String(count),
      target && count >= target ? " ✓ done" : ""))));
  const last = lastStanding();
  const undo = document.querySelector("#undo-recording");
  undo.disabled = !last;
  undo.title = last ? `Retract #${last.id} (${objectName(last.object)}, `
    + `${last.sequence.join(" → ")}, subject ${last.subject})`
    : "Nothing recorded in this session to undo";
}

/** Fill the subject picker with the subjects who recorded last (needs a token: else quiet). */
async function loadSubjects() {
  if (!storedToken()) return;
  try {
    const subjects = await api.get("/subjects", { limit: 10 });
    state.target = subjects.session_target;
    document.querySelector("#recent-subjects").replaceChildren(...subjects.recent.map((s) =>
      el("option", { value: s.subject },
        `${s.demonstrations} demonstration${s.demonstrations === 1 ? "" : "s"}, last `
        + format.clock(s.last_at))));
    renderSession();
  } catch (error) {
    if (!(error instanceof ApiError)) throw error; // the picker is a help: recording goes on
  }
}

/** Retract this session's last standing recording after a confirmation (as the Data page). */
async function confirmUndo() {
  const last = lastStanding();
  if (!last) return;
  const dialog = document.querySelector("#undo-dialog");
  const button = document.querySelector("#undo-recording");
  document.querySelector("#undo-what").textContent = `#${last.id}: ${objectName(last.object)}, `
    + `${last.sequence.join(" → ")}, subject ${last.subject}, recorded ${format.clock(last.at)}.`;
  if (!(await confirmed(dialog, "retract", button))) return;
  try {
    await api.delete(`/demonstrations/${last.id}`, { askReason: RECORD_REASON });
    markRetracted(last.id);
    result.replaceChildren(el("p", { class: "ok" }, el("strong",
      {}, `Demonstration #${last.id} retracted`),
    ": its counts were subtracted; the record stays in the log, marked retracted."));
  } catch (error) {
    if (error instanceof ApiError && error.status === 409) {
      markRetracted(last.id); // retracted elsewhere (the Data page) already
      result.replaceChildren(el("p", {}, `Demonstration #${last.id} was already retracted.`));
    } else {
      result.replaceChildren(el("p", { class: "problem" },
        `Could not retract #${last.id}: ${error.message}`));
    }
  }
  renderSession();
  loadSubjects();
  button.focus();
}

function bindControls() {
  objectChoice.addEventListener("change", () => advance());
  bindSkipDialog({ catalog: state.catalog, query: () => state.query, subject: form.subject,
    objectName, result, skipped: (subject) => {
      if (subject && subject !== form.subject.value.trim()) {
        form.subject.value = subject; // the subject at the station now
        state.carried = null;
        renderCarried();
        renderSession();
      }
      return advance({ skip: true });
    } });
  document.querySelector("#undo-recording").addEventListener("click", confirmUndo);
  document.querySelector("#same-subject").addEventListener("click", () => {
    state.carried = null;
    renderCarried();
    palette.search.focus();
  });
  form.subject.addEventListener("input", () => {
    state.carried = null;
    renderCarried();
    renderSession();
  });
  const query = () => state.query;
  document.querySelector("#show-start").addEventListener("click", () =>
    hand.show(query().start, query().object));
  document.querySelector("#show-goal").addEventListener("click", () =>
    hand.show(query().goal, query().object));
  document.querySelector("#show-both").addEventListener("click", () =>
    hand.play([query().start, query().goal, query().start], query().object));
  document.querySelector("#undo").addEventListener("click", undo);
  document.querySelector("#clear").addEventListener("click", () => {
    // The start grasp stays: it is the query's, and the sequence begins there again.
    state.sequence = state.query ? [state.query.start] : [];
    glove.forget();
    sequenceChanged();
  });
  document.querySelector("#play-sequence").addEventListener("click", () =>
    hand.play(state.sequence, currentObject()));
  form.addEventListener("submit", record);
  // Enter in a text field would submit the form (with an unfinished sequence): it moves on to
  // the grasps instead; Record or Ctrl+Enter records.
  for (const field of [form.subject, form.notes]) {
    field.addEventListener("keydown", (event) => {
      if (event.key !== "Enter" || event.ctrlKey || event.metaKey) return;
      event.preventDefault();
      palette.search.focus();
    });
  }
  form.addEventListener("input", (event) => {
    if (event.target.name) clearFieldError(form, event.target.name);
  });
  bindShortcuts(form, { allowWhileTyping: (field) => field === palette.search && !field.value });
  bindShortcuts(document.querySelector("#session-progress"));
}

let pending = Promise.resolve();

/** Change the query (object chosen, skip, a new token), one change after another; `when`
 * is checked when the change's turn comes. */
function advance(options = {}, when = () => true) {
  pending = pending.then(() => (when() ? nextQuery(options) : null))
    .catch((error) => showError(form, error));
  return pending;
}

async function main() {
  initPage();
  hand = new HandView(document.querySelector("#hand"), {
    caption: (status) => (state.catalog ? viewCaption(status, state.catalog) : ""),
  });
  const [catalog, settings] = await Promise.all([loadCatalog(), api.get("/settings")]);
  // Recording needs a token: ask at once, once (a refused one was forgotten by these reads).
  if (!storedToken()) askForToken(RECORD_REASON);
  state.catalog = catalog;
  state.horizon = settings.horizon;
  glove = new GloveProposal(document.querySelector("#glove-file"),
    document.querySelector("#glove-status"), {
      catalog,
      context: () => ({ object: currentObject(), subject: form.subject.value.trim() }),
      onPropose: (sequence) => {
        state.sequence = [...sequence];
        sequenceChanged();
        hand.play(sequence, currentObject());
      },
      onSwap: (index, grasp) => {
        state.sequence[index] = grasp;
        sequenceChanged();
        hand.show(grasp, currentObject());
      },
    });
  objectOptions(objectChoice, catalog.objects, { value: "", label: "Any (the queue picks)" });
  palette = new GraspPalette(document.querySelector("#palette"), catalog.grasps,
    { onPick: addGrasp });
  // A reload keeps the session: its recordings, and its last subject (carried over).
  if (lastSubject()) {
    form.subject.value = lastSubject();
    state.carried = { subject: lastSubject(), id: lastStanding()?.id ?? null };
  }
  renderSession();
  loadSubjects();
  await hand.start();
  bindControls();
  addEventListener("pagehide", () => {
    if (state.claimed && state.query) releaseQuery(state.query, true);
  });
  // Lease as soon as there is a token, unless the operator is already entering a sequence
  // (the next query is leased at its submission).
  addEventListener(TOKEN_EVENT, () => {
    loadSubjects();
    advance({ replay: false },
      () => storedToken() && !state.claimed && state.sequence.length <= 1);
  });
  await advance();
  hand.embed(); // the query and the palette are on screen: now the 3D view may start
}

main();
